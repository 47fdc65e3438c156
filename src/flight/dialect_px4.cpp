// PX4: commanded in OFFBOARD (main mode 6 in bits 16..23 of custom_mode), which it enters only
// on a stream of set-points; handed over with AUTO.LOITER; its hover throttle MPC_THR_HOVER.

#include "slung/flight/dialect.hpp"

namespace slung::flight {
namespace {

constexpr std::uint32_t kPx4Offboard = 6u << 16, kPx4Posctl = 3u << 16;

class Px4Dialect final : public AutopilotDialect {
 public:
  bool commandable(std::uint32_t custom_mode) const override {
    return ((custom_mode >> 16) & 0xFF) == 6;
  }
  std::string commanded_mode_name() const override { return "OFFBOARD"; }
  std::uint32_t guided_mode() const override { return kPx4Offboard; }
  bool ardupilot_parameters() const override { return false; }
  const safety::Bound& hover_throttle_range() const override { return safety::kHoverThrottlePx4; }
  bool hover_setpoints_before_start() const override { return true; }
  // AUTO.LOITER: main mode 4, sub mode 3 (custom mode enabled)
  HoldCommand hold() const override {
    return {true, {1.0f, 4.0f, 3.0f, 0, 0, 0, 0}, "AUTO.LOITER (MAV_CMD_DO_SET_MODE)"};
  }
  mavlink::Heartbeat sitl_heartbeat(bool commandable) const override {
    return mavlink::Heartbeat{commandable ? kPx4Offboard : kPx4Posctl, 2, 12, 0x89, 4, 3};
  }
  // the operator switches to OFFBOARD once set-points have streamed for 1 s
  bool sitl_commandable_at_start() const override { return false; }
};

}  // namespace

std::unique_ptr<AutopilotDialect> make_px4_dialect(std::uint32_t) {
  return std::make_unique<Px4Dialect>();
}

}  // namespace slung::flight
