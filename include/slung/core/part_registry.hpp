#pragma once
// The registered parts of one role (the controllers, the load estimators): the built-in ones
// first, then those a program adds, each by its unique name. A Part has a `name` and a
// `make` factory. Used when a configuration is built, never in a control step.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace slung {

template <typename Part>
class PartRegistry {
 public:
  /// role: how messages name a part of it ("controller").
  PartRegistry(std::string role, std::vector<Part> built_in)
      : role_(std::move(role)), parts_(std::move(built_in)) {}

  const std::vector<Part>& parts() const { return parts_; }
  /// The part of a name, or null.
  const Part* find(const std::string& name) const {
    for (const Part& p : parts_)
      if (p.name == name) return &p;
    return nullptr;
  }
  /// std::invalid_argument for an empty or taken name or a part without a factory.
  void add(Part part) {
    if (part.name.empty()) throw std::invalid_argument("a " + role_ + " needs a name");
    if (find(part.name))
      throw std::invalid_argument(role_ + " '" + part.name + "' is registered already");
    if (!part.make) throw std::invalid_argument(role_ + " '" + part.name + "' has no factory");
    parts_.push_back(std::move(part));
    ++generation_;
  }
  /// Bumped by each add().
  std::size_t generation() const { return generation_; }

 private:
  std::string role_;
  std::vector<Part> parts_;
  std::size_t generation_ = 0;
};

}  // namespace slung
