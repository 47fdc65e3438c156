#include "slung/guidance/route.hpp"

#include <utility>

namespace slung {

WaypointRoute::WaypointRoute(RouteParams params) : params_(std::move(params)) {
  if (params_.waypoints.empty()) params_.waypoints.push_back(Vec3::Zero());
}

void WaypointRoute::reset() {
  index_ = 0;
  time_inside_ = 0.0;
  finished_ = false;
  waiting_ = params_.start_delay > 0.0;
  started_ = false;
  elapsed_ = 0.0;
}

const Vec3& WaypointRoute::update(const Vec3& p_N, double dt) {
  if (!started_) {
    hover_ = p_N;
    started_ = true;
  }
  if (waiting_) {
    // hover until the start delay has passed (elapsed counts the calls before this one)
    if (elapsed_ + 1e-9 < params_.start_delay) {
      elapsed_ += dt;
      return hover_;
    }
    waiting_ = false;
  }
  if (finished_) return target();
  if ((p_N - target()).norm() <= params_.acceptance_radius) {
    time_inside_ += dt;
    if (time_inside_ >= params_.hold_time) {
      if (index_ + 1 < params_.waypoints.size()) {
        ++index_;
        time_inside_ = 0.0;
      } else {
        finished_ = true;
      }
    }
  } else {
    time_inside_ = 0.0;
  }
  return target();
}

}  // namespace slung
