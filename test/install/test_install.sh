#!/usr/bin/env bash
# Install test: installs hbvs from the build tree into a temporary prefix (what `catkin_make install`
# does), then, in an environment that knows only that prefix and the system (no devel space, no
# source tree), runs the key-frame tool's --help, checks the nodelets are declared, and runs a short
# positioning demo with roslaunch. Writes a JUnit file (argument 1) with one test case per check.
#   test/install/test_install.sh RESULT.xml BUILD_DIR
set -uo pipefail
out=$1
build=$2
export PATH=/usr/bin:/bin:/usr/sbin:/sbin
tmp=$(mktemp -d /tmp/hbvs_install_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cases=()
fail=0
record() {  # name status(0 ok) message
  local msg
  msg=$(printf '%s' "$3" | tail -c 3000 | sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g')
  if [ "$2" -eq 0 ]; then
    cases+=("<testcase classname=\"install\" name=\"$1\"/>")
  else
    cases+=("<testcase classname=\"install\" name=\"$1\"><failure message=\"$1 failed\">$msg</failure></testcase>")
    fail=$((fail + 1))
  fi
}

# 1. Install: the package's files into the temporary prefix, the workspace's setup files beside them.
log=$(cmake --install "$build" --prefix "$tmp/install" 2>&1)
rc=$?
# catkin writes the setup files with the configured prefix: install there too, then copy them.
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")
log="$log
$(cmake --install "$build" 2>&1)"
rc=$((rc + $?))
for f in setup.bash setup.sh local_setup.bash local_setup.sh _setup_util.py env.sh .catkin .rosinstall; do
  [ -e "$prefix/$f" ] && cp -a "$prefix/$f" "$tmp/install/"
done
[ -f "$tmp/install/setup.bash" ] || { rc=1; log="$log
no setup.bash in $prefix"; }
record install "$rc" "$log"

# Everything below runs with only the install space sourced, from a directory outside the tree.
run() {
  env -i HOME="$tmp" PATH=/usr/bin:/bin ROS_HOME="$tmp/ros" MPLCONFIGDIR="$tmp/mpl" \
    bash -c "cd '$tmp' && source '$tmp/install/setup.bash' && $1" 2>&1
}

# 2. The package resolves to the install space.
log=$(run 'rospack find hbvs')
[ "$log" = "$tmp/install/share/hbvs" ]
record package_in_install_space $? "rospack find hbvs: $log"

# 3. The key-frame tool (a Python tool installed with catkin_install_python).
log=$(run 'rosrun hbvs hbvs_keyframes.py --help')
rc=$?
[ $rc -eq 0 ] && grep -q -- '--rate' <<<"$log"
record keyframes_tool_help $? "$log"

# 4. The nodelets are declared and their library is installed.
log=$(run 'rospack plugins --attrib=plugin nodelet | grep "^hbvs " && ls "$(rospack find hbvs)/../../lib/libhbvs_nodelets.so"')
record nodelets_declared $? "$log"

# 5. A short positioning demo from the install space (320x240, a moderate start).
port=$((20000 + RANDOM % 20000))
log=$(run "timeout 240 roslaunch -p $port hbvs positioning_demo.launch feature:=intensity width:=320 height:=240 \
  blur_sigma:=2.0 start:='[0.02, -0.015, -0.78, 2.0, -2.0, 4.0]' time_limit:=60 results_dir:=$tmp/results")
grep -q 'converged=true' <<<"$log"
record positioning_demo $? "$log"

mkdir -p "$(dirname "$out")"
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo "<testsuite name=\"install\" tests=\"${#cases[@]}\" failures=\"$fail\" errors=\"0\" skipped=\"0\">"
  printf '%s\n' "${cases[@]}"
  echo '</testsuite>'
} > "$out"
exit 0
