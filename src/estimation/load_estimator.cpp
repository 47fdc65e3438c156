#include "slung/estimation/load_estimator.hpp"

#include <stdexcept>

#include "slung/estimation/encoder_load_estimator.hpp"
#include "slung/estimation/swing_load_estimator.hpp"

namespace slung {
namespace {

// the swing estimator's factory, with or without the encoders fused in
LoadEstimatorPart swing_part(std::string name, std::string description, bool fuse) {
  LoadEstimatorPart p;
  p.name = std::move(name);
  p.description = std::move(description);
  p.needs_imu = true;
  p.needs_load_angles = false;  // imu+encoders fuses them when they deliver
  p.fields = &SwingLoadEstimator::fields;
  p.check = &SwingLoadEstimator::check;
  p.make = [fuse](const PartParams& params, const LoadEstimatorContext& context) {
    return std::make_unique<SwingLoadEstimator>(
        params.value<SwingLoadEstimatorParams>(kSwingEstimatorKey), context, fuse);
  };
  return p;
}

struct Registry {
  std::vector<LoadEstimatorPart> parts;
  std::size_t generation = 0;
};

Registry& registry() {
  static Registry r = [] {
    Registry out;
    // the registration lines: one a part
    LoadEstimatorPart encoders;
    encoders.name = "encoders";
    encoders.description = "the encoders under the UAV (the paper's)";
    encoders.needs_load_angles = true;
    encoders.make = [](const PartParams&, const LoadEstimatorContext& context) {
      return std::make_unique<EncoderLoadEstimator>(context);
    };
    out.parts.push_back(std::move(encoders));
    out.parts.push_back(swing_part(
        "imu", "the swing estimator on the autopilot's IMU and attitude with no payload sensor",
        false));
    out.parts.push_back(
        swing_part("imu+encoders", "the swing estimator with the encoders fused in", true));
    return out;
  }();
  return r;
}

}  // namespace

const std::vector<LoadEstimatorPart>& load_estimator_parts() { return registry().parts; }

void register_load_estimator(LoadEstimatorPart part) {
  if (part.name.empty()) throw std::invalid_argument("a load estimator needs a name");
  if (find_load_estimator(part.name))
    throw std::invalid_argument("load estimator '" + part.name + "' is registered already");
  if (!part.make) throw std::invalid_argument("load estimator '" + part.name + "' has no factory");
  registry().parts.push_back(std::move(part));
  ++registry().generation;
}

const LoadEstimatorPart* find_load_estimator(const std::string& name) {
  for (const auto& p : registry().parts)
    if (p.name == name) return &p;
  return nullptr;
}

std::size_t load_estimator_generation() { return registry().generation; }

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
