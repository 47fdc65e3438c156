// ArduCopter: commanded in GUIDED (custom_mode flight.mode_number, 4; GUIDED_NOGPS 20), handed
// over with a position target there, its hover throttle MOT_THST_HOVER.

#include <string>

#include "slung/flight/dialect.hpp"

namespace slung::flight {
namespace {

class ArduPilotDialect final : public AutopilotDialect {
 public:
  explicit ArduPilotDialect(std::uint32_t mode) : mode_(mode) {}
  bool commandable(std::uint32_t custom_mode) const override { return custom_mode == mode_; }
  std::string commanded_mode_name() const override {
    return "the guided mode " + std::to_string(mode_);
  }
  std::uint32_t guided_mode() const override { return mode_; }
  bool ardupilot_parameters() const override { return true; }
  const safety::Bound& hover_throttle_range() const override {
    return safety::kHoverThrottleArduPilot;
  }
  bool hover_setpoints_before_start() const override { return false; }
  // GUIDED's position hold: ArduCopter applies a position target in GUIDED only, so the hold
  // cannot override a pilot's mode
  HoldCommand hold() const override {
    return {false, {}, "position hold (SET_POSITION_TARGET_LOCAL_NED)"};
  }
  mavlink::Heartbeat sitl_heartbeat(bool) const override {
    return mavlink::Heartbeat{mode_, 2, 3, 0x89, 4, 3};
  }
  bool sitl_commandable_at_start() const override { return true; }  // GUIDED from the start

 private:
  std::uint32_t mode_;
};

}  // namespace

std::unique_ptr<AutopilotDialect> make_ardupilot_dialect(std::uint32_t mode_number) {
  return std::make_unique<ArduPilotDialect>(mode_number);
}

}  // namespace slung::flight
