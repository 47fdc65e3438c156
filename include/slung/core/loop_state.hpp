#pragma once
// A part's dynamic state as numbers, for the loop analysis (analysis/loop_analysis.hpp):
// each part of the closed loop that carries a state from one control step to the next
// (the plant, the sensors' delay lines and filters, the damping's angle history, the load
// estimator's filter, the controller's integrators) names its blocks to a StateVisitor in a
// fixed order, and the same function reads them out or writes them back. Only what the
// next step depends on through the loop belongs here: what moves with the reference alone
// (the reference model, the input shapers), counters, and slow parameters an estimator
// identifies are held at the operating point by the analysis, which copies the whole loop;
// what it holds and must wait for (a filter's covariance) is named as StateKind::kHeld.
// A block of positions in NED (StateKind::kPositionN) moves with the reference on a
// constant-velocity leg, so the analysis reads it relative to the reference.
//
// Not a real-time path: visitors may allocate.

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace slung {

enum class StateKind : std::uint8_t {
  kValue,      ///< any number
  kPositionN,  ///< x, y, z of a position in NED [m] (size 3)
  /// not a state of the linearization but what it is held at (a covariance): the analysis
  /// flies until it has converged, and never writes it
  kHeld,
};

class StateVisitor {
 public:
  virtual ~StateVisitor() = default;
  /// A block of `size` numbers named `name` (with index >= 0: name[index]). A reading
  /// visitor copies them out; a writing one (writes() true) overwrites them.
  virtual void visit(const std::string& name, int index, double* data, int size,
                     StateKind kind) = 0;
  /// True while the visitor writes the state back into the parts: a part whose state is
  /// kept in other coordinates than it shows (a unit vector as two angles) converts back.
  virtual bool writes() const = 0;

  /// A fixed-size Eigen block, or one number.
  template <typename Derived>
  void operator()(const char* name, Eigen::MatrixBase<Derived>& x,
                  StateKind kind = StateKind::kValue, int index = -1) {
    visit(prefix_ + name, index, x.derived().data(), static_cast<int>(x.size()), kind);
  }
  void operator()(const char* name, double& x, int index = -1) {
    visit(prefix_ + name, index, &x, 1, StateKind::kValue);
  }

  /// Names below a part ("controller.", "estimator."): prefixes the visits in its scope.
  class Scope {
   public:
    Scope(StateVisitor& v, const char* prefix) : v_(v), saved_(v.prefix_) { v.prefix_ += prefix; }
    ~Scope() { v_.prefix_ = saved_; }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StateVisitor& v_;
    std::string saved_;
  };

 private:
  std::string prefix_;
};

}  // namespace slung
