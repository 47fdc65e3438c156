#include "slung/estimation/load_estimator.hpp"

#include <stdexcept>

#include "slung/core/part_registry.hpp"
#include "slung/estimation/encoder_load_estimator.hpp"
#include "slung/estimation/swing_load_estimator.hpp"

namespace slung {
namespace {

// the swing estimator's factory, with or without the encoders fused in
LoadEstimatorPart swing_part(std::string name, std::string description, bool fuse) {
  return LoadEstimatorPart{
      .name = std::move(name),
      .description = std::move(description),
      .needs_imu = true,
      .needs_load_angles = false,  // imu+encoders fuses them when they deliver
      .fields = &SwingLoadEstimator::fields,
      .check = &SwingLoadEstimator::check,
      .make = [fuse](const PartParams& params,
                     const LoadEstimatorContext& context) -> std::unique_ptr<LoadEstimator> {
        return std::make_unique<SwingLoadEstimator>(
            params.value<SwingLoadEstimatorParams>(kSwingEstimatorKey), context, fuse);
      },
  };
}

PartRegistry<LoadEstimatorPart>& registry() {
  // the registration lines: one a part
  static PartRegistry<LoadEstimatorPart> r(
      "load estimator",
      {LoadEstimatorPart{.name = "encoders",
                         .description = "the encoders under the UAV (the paper's)",
                         .needs_imu = false,
                         .needs_load_angles = true,
                         .fields = nullptr,
                         .check = {},
                         .make = [](const PartParams&, const LoadEstimatorContext& context)
                             -> std::unique_ptr<LoadEstimator> {
                           return std::make_unique<EncoderLoadEstimator>(context);
                         }},
       swing_part("imu",
                  "the swing estimator on the autopilot's IMU and attitude with no payload "
                  "sensor",
                  false),
       swing_part("imu+encoders", "the swing estimator with the encoders fused in", true)});
  return r;
}

}  // namespace

const std::vector<LoadEstimatorPart>& load_estimator_parts() { return registry().parts(); }
void register_load_estimator(LoadEstimatorPart part) { registry().add(std::move(part)); }
const LoadEstimatorPart* find_load_estimator(const std::string& name) {
  return registry().find(name);
}
std::size_t load_estimator_generation() { return registry().generation(); }

bool needs_imu(const LoadEstimatorConfig& config) {
  const LoadEstimatorPart* p = find_load_estimator(config.type);
  return p && p->needs_imu;
}

bool needs_load_angles(const LoadEstimatorConfig& config) {
  const LoadEstimatorPart* p = find_load_estimator(config.type);
  return p && p->needs_load_angles;
}

std::unique_ptr<LoadEstimator> make_load_estimator(const LoadEstimatorConfig& config) {
  const LoadEstimatorPart* p = find_load_estimator(config.type);
  if (!p) throw std::invalid_argument("estimator.type = " + config.type + " is not registered");
  return p->make(config.params, config.context);
}

}  // namespace slung
