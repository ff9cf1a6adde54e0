cmake_minimum_required(VERSION 3.10)
project(hbvs)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Portable by default: no -march=native, no -ffast-math (it would break the NaN checks).
add_compile_options(-Wall -Wextra -Werror)

find_package(catkin REQUIRED COMPONENTS
  roscpp std_msgs std_srvs sensor_msgs geometry_msgs rosgraph_msgs image_transport cv_bridge
  tf2 tf2_ros tf2_eigen rosbag message_generation dynamic_reconfigure nodelet pluginlib roslib)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

add_message_files(FILES ServoStatus.msg SimPoseError.msg)
add_service_files(FILES SetImage.srv SavePath.srv SetPose.srv SetIllumination.srv)
generate_messages(DEPENDENCIES std_msgs sensor_msgs geometry_msgs)
generate_dynamic_reconfigure_options(cfg/Servo.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES hbvs_core hbvs_sim_core
  CATKIN_DEPENDS message_runtime std_msgs sensor_msgs geometry_msgs dynamic_reconfigure
  DEPENDS OpenCV)

# ---- ROS-free core: histograms, features (one file each, src/core/features/), control law ----
add_library(hbvs_core
  src/core/image_ops.cpp
  src/core/features/feature.cpp
  src/core/features/registry.cpp
  src/core/features/intensity.cpp
  src/core/features/hs_synth.cpp
  src/core/features/hue_saturation.cpp
  src/core/features/hog.cpp
  src/core/features/photometric.cpp
  src/core/control_law.cpp
  src/core/convergence.cpp
  src/core/positioning_loop.cpp
  src/core/se3.cpp
  src/core/path_follower.cpp
  src/core/path_localiser.cpp
  src/core/keyframes.cpp
  src/core/config.cpp)
target_include_directories(hbvs_core PUBLIC include)
target_include_directories(hbvs_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(hbvs_core PUBLIC ${OpenCV_LIBS} yaml-cpp)

# ---- ROS-free planar-scene simulator: scenes, renderer, kinematics, in-process loops ----
add_library(hbvs_sim_core
  src/sim/scene.cpp
  src/sim/renderer.cpp
  src/sim/kinematics.cpp
  src/sim/simulation.cpp)
target_link_libraries(hbvs_sim_core PUBLIC hbvs_core)

# ---- ROS nodes (thin wrappers) ----
include_directories(include)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS})
# The nodes' classes, once: linked by the executables and the nodelets.
add_library(hbvs_nodes src/nodes/servo_node.cpp src/nodes/camera_input.cpp src/nodes/goal_services.cpp
  src/nodes/servo_status.cpp src/nodes/servo_params.cpp src/nodes/positioning_mode.cpp
  src/nodes/path_mode.cpp src/nodes/sim_node.cpp)
target_link_libraries(hbvs_nodes hbvs_sim_core ${catkin_LIBRARIES} Threads::Threads)
add_dependencies(hbvs_nodes ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
add_executable(hbvs_sim src/nodes/hbvs_sim_node.cpp)
target_link_libraries(hbvs_sim hbvs_nodes)
add_executable(hbvs_servo src/nodes/hbvs_servo_node.cpp)
target_link_libraries(hbvs_servo hbvs_nodes)
# hbvs/ServoNodelet, hbvs/SimNodelet (nodelet_plugins.xml)
add_library(hbvs_nodelets src/nodes/nodelets.cpp)
target_link_libraries(hbvs_nodelets hbvs_nodes)

# ---- Convergence study (no ROS) ----
add_executable(hbvs_study src/tools/hbvs_study.cpp src/tools/study/options.cpp src/tools/study/run.cpp
  src/tools/study/report.cpp)
target_link_libraries(hbvs_study hbvs_sim_core Threads::Threads)
target_compile_definitions(hbvs_study PRIVATE HBVS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

add_executable(hbvs_path_study src/tools/hbvs_path_study.cpp)
target_link_libraries(hbvs_path_study hbvs_sim_core)
target_compile_definitions(hbvs_path_study PRIVATE HBVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ---- Benchmark (not a test) ----
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(hbvs_benchmark src/tools/hbvs_benchmark.cpp)
  target_link_libraries(hbvs_benchmark hbvs_sim_core benchmark::benchmark)
  target_compile_definitions(hbvs_benchmark PRIVATE HBVS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()

install(TARGETS hbvs_core hbvs_sim_core hbvs_nodes hbvs_nodelets hbvs_sim hbvs_servo hbvs_study hbvs_path_study
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/hbvs/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config data DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The Python nodes and tools the launch files and users run (one directory: they import each other).
catkin_install_python(PROGRAMS scripts/hbvs_positioning.py scripts/hbvs_keyframes.py scripts/hbvs_visual_path.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- Tests ----
if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(hbvs_unit_tests
    test/unit/test_main.cpp
    test/unit/test_bspline.cpp
    test/unit/test_scene.cpp
    test/unit/test_features.cpp
    test/unit/test_depth.cpp
    test/unit/test_feature_options.cpp
    test/unit/test_control.cpp
    test/unit/test_command.cpp
    test/unit/test_convergence.cpp
    test/unit/test_closed_loop.cpp
    test/unit/test_loop_policies.cpp
    test/unit/test_loop_light.cpp
    test/unit/test_path.cpp
    test/unit/test_config.cpp)
  target_link_libraries(hbvs_unit_tests hbvs_sim_core)
  target_compile_definitions(hbvs_unit_tests PRIVATE HBVS_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                 HBVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  catkin_add_gtest(hbvs_study_test test/unit/test_main.cpp test/unit/test_study.cpp)
  add_dependencies(hbvs_study_test hbvs_study)
  target_compile_definitions(hbvs_study_test PRIVATE HBVS_STUDY_EXE="$<TARGET_FILE:hbvs_study>")
  catkin_add_gtest(hbvs_no_alloc_test test/unit/test_main.cpp test/unit/test_no_alloc.cpp)
  target_link_libraries(hbvs_no_alloc_test hbvs_sim_core)
  target_compile_definitions(hbvs_no_alloc_test PRIVATE HBVS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

  find_package(rostest REQUIRED)
  # rostests start the nodes: make sure they are built (catkin_make run_tests builds tests only).
  add_custom_target(hbvs_rostest_deps DEPENDS hbvs_sim hbvs_servo hbvs_nodelets)
  foreach(t sim sim_realtime servo_bad_input servo_shutdown servo_nodelets servo_camera servo_pioneer servo_output_frame keyframes servo_keyframes_bad visual_path servo_noisy_camera servo_command_limits servo_depth visual_path_lost)
    add_rostest(test/rostest/${t}.test DEPENDENCIES hbvs_rostest_deps)
  endforeach()
  foreach(r 30 60)
    add_rostest(test/rostest/visual_path_rate.test ARGS rate:=${r} DEPENDENCIES hbvs_rostest_deps)
  endforeach()
  foreach(f intensity hs_synth hs hog photometric)
    add_rostest(test/rostest/servo_closed_loop.test ARGS feature:=${f} DEPENDENCIES hbvs_rostest_deps)
  endforeach()
  # hbvs installed into a temporary prefix; the key-frame tool, the nodelets and a short positioning
  # demo run from there alone (test/install/test_install.sh).
  catkin_run_tests_target("install" "hbvs_install" "install-hbvs.xml"
    COMMAND "${PROJECT_SOURCE_DIR}/test/install/test_install.sh ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/install-hbvs.xml ${CMAKE_BINARY_DIR}"
    DEPENDENCIES hbvs_rostest_deps hbvs_study hbvs_path_study)
endif()
