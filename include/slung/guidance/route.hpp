#pragma once
// A waypoint route feeding the reference model: the active waypoint is the target x_d of
// eq. (53); it advances once the vehicle has stayed within the acceptance radius for the
// hold time. A single step is a one-leg route.

#include <cstddef>
#include <vector>

#include "slung/core/types.hpp"

namespace slung {

struct RouteParams {
  std::vector<Vec3> waypoints;     ///< NED positions [m], visited in order (at least one)
  double acceptance_radius = 0.5;  ///< [m], vehicle distance that counts as reached
  double hold_time = 0.0;          ///< [s], time to stay within the radius before advancing
  double start_delay = 0.0;        ///< [s], hover at the start position before the route begins
};

class WaypointRoute {
 public:
  /// The waypoint list is copied once here; update() never allocates.
  explicit WaypointRoute(RouteParams params);

  void reset();

  /// Advance the route by dt [s] given the vehicle position; returns the active target.
  /// During the start delay the target is the position of the first call (hover).
  const Vec3& update(const Vec3& vehicle_position_N, double dt);

  const Vec3& target() const { return waiting_ ? hover_ : params_.waypoints[index_]; }
  const Vec3& final_waypoint() const { return params_.waypoints.back(); }
  std::size_t active_index() const { return index_; }
  std::size_t size() const { return params_.waypoints.size(); }
  /// True once the last waypoint has been reached and held.
  bool finished() const { return finished_; }

 private:
  RouteParams params_;
  std::size_t index_ = 0;
  double time_inside_ = 0.0;
  bool finished_ = false;
  bool waiting_ = false;
  bool started_ = false;
  double elapsed_ = 0.0;
  Vec3 hover_ = Vec3::Zero();
};

}  // namespace slung
