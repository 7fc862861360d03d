// ffplan: planning maneuvers of planar free-floating space robots (Papadopoulos & Nanos).
// The core: header-only, Eigen only, templated on Scalar, no heap, no exceptions.
// The CVODE verifier lives in ffplan/verify.hpp (CMake target ffplan::verify).
#pragma once

#include "ffplan/status.hpp"
#include "ffplan/params.hpp"
#include "ffplan/dynamics.hpp"
#include "ffplan/polynomial.hpp"
#include "ffplan/transform.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/lp.hpp"
#include "ffplan/reachability.hpp"
#include "ffplan/general_transform.hpp"
#include "ffplan/general_planner.hpp"
#include "ffplan/version.hpp"
