// hbvs/ServoNodelet and hbvs/SimNodelet: the nodes' classes in a nodelet manager (zero-copy images
// between nodelets of one manager, e.g. a camera driver's). Thin wrappers: the same ServoNode and
// SimNode as the executables.
//   ServoNodelet: its callbacks on the nodelet's single-threaded queue (one at a time, as in the node).
//   SimNodelet: its services and command callbacks on the multi-threaded queue (SimNode guards its
//   state with a mutex), its render loop on a thread of its own.
#include "servo_node.h"
#include "sim_node.h"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>
#include <thread>

namespace hbvs_ros
{
class ServoNodelet : public nodelet::Nodelet
{
public:
  ~ServoNodelet() override
  {
    if (node_)
      node_->shutdown("nodelet unloaded");
  }

private:
  void onInit() override
  {
    try
    {
      node_ = std::make_unique<ServoNode>(getNodeHandle(), getPrivateNodeHandle());
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("hbvs_servo: %s (the nodelet does nothing until it is loaded again)", e.what());
    }
  }
  std::unique_ptr<ServoNode> node_;
};

class SimNodelet : public nodelet::Nodelet
{
public:
  ~SimNodelet() override
  {
    if (node_)
      node_->stop();
    if (loop_.joinable())
      loop_.join();
  }

private:
  void onInit() override
  {
    try
    {
      node_ = std::make_unique<SimNode>(getMTNodeHandle(), getMTPrivateNodeHandle());
      loop_ = std::thread([this] { node_->run(); });
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("hbvs_sim: %s (the nodelet does nothing until it is loaded again)", e.what());
    }
  }
  std::unique_ptr<SimNode> node_;
  std::thread loop_;
};
}  // namespace hbvs_ros

PLUGINLIB_EXPORT_CLASS(hbvs_ros::ServoNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(hbvs_ros::SimNodelet, nodelet::Nodelet)
