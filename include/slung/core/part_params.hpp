#pragma once
// The parameters of a role's parts (an estimator, a controller): each part's own struct, kept
// by its key, and the fields a part tells of them. A scenario holds the parts' parameters
// without knowing their types; the io layer turns each part's fields into scenario fields.
// Used when a configuration is built, never in a control step.

#include <Eigen/Core>
#include <any>
#include <functional>
#include <limits>
#include <map>
#include <string>

namespace slung {

/// The values a number field allows.
struct ParamRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;
  bool allow_inf = false;  ///< +inf accepted as a value ("no limit")
};
inline ParamRange positive_range() { return {0.0, std::numeric_limits<double>::infinity()}; }
inline ParamRange non_negative_range() {
  return {0.0, std::numeric_limits<double>::infinity(), false, true};
}

/// Each part's parameter struct by its key, default-constructed on first use; copyable.
class PartParams {
 public:
  /// The struct under `key`, created with its defaults if absent. Asking for another type
  /// than the one stored is a programming error (std::bad_any_cast).
  template <typename P>
  P& get(const std::string& key) {
    std::any& slot = parts_[key];
    if (!slot.has_value()) slot = P{};
    return std::any_cast<P&>(slot);
  }
  /// A copy of the struct under `key`, or its defaults.
  template <typename P>
  P value(const std::string& key) const {
    const auto it = parts_.find(key);
    return it == parts_.end() ? P{} : std::any_cast<const P&>(it->second);
  }

 private:
  std::map<std::string, std::any> parts_;
};

/// What a part tells of its fields: a name below its role's section ("accel_noise" of
/// estimator.*), the unit, the range, a one-line description and where the value lives.
class ParamFieldSink {
 public:
  virtual ~ParamFieldSink() = default;
  virtual void number(const std::string& name, const std::string& unit, const ParamRange& range,
                      const std::string& description,
                      std::function<double&(PartParams&)> value) = 0;
  virtual void flag(const std::string& name, const std::string& description,
                    std::function<bool&(PartParams&)> value) = 0;
  /// A number kept in SI but written in `unit`: the part holds file value x scale (degrees
  /// written for radians kept: pi / 180); the range is in the written unit.
  virtual void scaled_number(const std::string& name, const std::string& unit,
                             const ParamRange& range, const std::string& description, double scale,
                             std::function<double&(PartParams&)> value) = 0;
  /// Three numbers [x, y, z], each in the range.
  virtual void vector3(const std::string& name, const std::string& unit, const ParamRange& range,
                       const std::string& description,
                       std::function<Eigen::Vector3d&(PartParams&)> value) = 0;
};

/// A number field of a member of P, the struct stored under `key`.
template <typename P>
void number_field(ParamFieldSink& sink, const std::string& key, const std::string& name,
                  const std::string& unit, const ParamRange& range, const std::string& description,
                  double P::*member) {
  sink.number(name, unit, range, description,
              [key, member](PartParams& p) -> double& { return p.get<P>(key).*member; });
}

}  // namespace slung
