// ffplan: a validated model of the robot. Building it from SystemParams checks the parameters once
// and holds the constants every planner and analysis needs: the inertia constants of Appendix A and
// the constants of the (u, v, w) transform of its mount point (Eq. 22 for the CM mount, the corrected
// Eq. 19 for any mount point).
#pragma once

#include "ffplan/dynamics.hpp"
#include "ffplan/general_transform.hpp"
#include "ffplan/status.hpp"
#include "ffplan/transform.hpp"

namespace ffplan {

/// Where the arm is mounted on the spacecraft.
enum class Mount : int {
  CenterOfMass = 0,  ///< r0 = 0: Section III.B of the paper (CM-mount transform, exact reachability)
  Offset = 1,        ///< r0 > 0: the corrected Eq. 19 transform (virtual manipulator Z)
};

/// Stable short name of a mount.
constexpr const char* to_string(Mount m) { return m == Mount::CenterOfMass ? "cm" : "offset"; }

/// Validated parameters with the constants of their mount. Plain data; make it with make_model().
template <class Scalar>
struct Model {
  SystemParams<Scalar> params;        ///< the validated parameters
  InertiaConstants<Scalar> k{};       ///< their inertia constants (Eq. A1)
  Mount mount = Mount::CenterOfMass;  ///< CenterOfMass when r_0 = 0, else Offset
  bool has_alpha = false;          ///< alpha is valid (CM mount with alpha3 > 0)
  CmCoefficients<Scalar> alpha{};  ///< Eq. 22 (CM mount)
  bool has_general = false;        ///< c is valid (any mount, unless degenerate)
  GeneralCoefficients<Scalar> c{}; ///< virtual-manipulator constants (derived Eq. 19)
  Status transform_status{};       ///< why the mount's transform is missing (DegenerateCoupling), if it is
};

/// Checks params once (SystemParams::validate) and computes the mount's constants. A degenerate
/// transform (DegenerateCoupling) is not an error here: the model still serves the dynamics and the
/// numeric planner; planners that need the transform report transform_status.
template <class Scalar>
Result<Model<Scalar>> make_model(const SystemParams<Scalar>& params) {
  const Status st = params.validate();
  if (!st) return forward_error<Model<Scalar>>(st);
  Model<Scalar> m;
  m.params = params;
  m.k = inertia_constants(params);
  m.mount = params.r(0) == Scalar(0) ? Mount::CenterOfMass : Mount::Offset;
  if (m.mount == Mount::CenterOfMass) {
    const auto a = cm_coefficients(params);
    m.has_alpha = a.ok();
    if (a) m.alpha = a.value;
    else m.transform_status = a.status;
  }
  const auto c = general_coefficients(params);
  m.has_general = c.ok();
  if (c) m.c = c.value;
  else if (m.transform_status.ok()) m.transform_status = c.status;
  return make_result(m);
}

}  // namespace ffplan
