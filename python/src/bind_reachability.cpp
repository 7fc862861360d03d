// ffplan._core: bindings of reachability.
#include "convert.hpp"

namespace ffplan_py {

namespace {
py::tuple active_state(const ActiveD& a) { return py::make_tuple(static_cast<int>(a.kind), a.w); }
ActiveD active_of(py::handle h) {
  const py::tuple t = py::reinterpret_borrow<py::tuple>(h);
  return ActiveD{static_cast<ffplan::Active>(t[0].cast<int>()), t[1].cast<double>()};
}
py::tuple end_state(const ReachEndD& e) {
  return py::make_tuple(e.theta0, e.b4, active_state(e.lower), active_state(e.upper));
}
ReachEndD end_of(py::handle h) {
  const py::tuple t = py::reinterpret_borrow<py::tuple>(h);
  ReachEndD e;
  e.theta0 = t[0].cast<double>();
  e.b4 = t[1].cast<double>();
  e.lower = active_of(t[2]);
  e.upper = active_of(t[3]);
  return e;
}
}  // namespace

void bind_reachability(py::module_& m) {
  py::class_<ActiveD>(m, "ActiveConstraint",
                      "A constraint that limits an interval end: kind 'h=+1' (arm stretched, theta2 - theta1 = 0) or\n"
                      "'h=-1' (arm folded, theta2 - theta1 = pi) at the path point w (Eq. 27 with equality), or\n"
                      "'b4_min' / 'b4_max' (the bound on b4 given); 'none' where no constraint was identified.")
      .def_property_readonly("kind", [](const ActiveD& a) { return std::string(ffplan::to_string(a.kind)); },
                             "'h=+1', 'h=-1', 'b4_min', 'b4_max' or 'none'")
      .def_property_readonly("w", [](const ActiveD& a) { return is_h_kind(a.kind) ? a.w : std::nan(""); },
                             "w = theta1 (rad) where h = +-1 is reached; nan for the b4 bounds")
      .def(py::pickle([](const ActiveD& a) { return active_state(a); }, [](const py::tuple& t) { return active_of(t); }))
      .def("__repr__", &active_repr);

  py::class_<IntervalD>(m, "Interval",
                        "An open interval (lo, hi) of feasible b4 (Eqs. 27, 31) with the constraint active at each end.")
      .def_readonly("lo", &IntervalD::lo, "lower limit (not itself feasible: the set is open)")
      .def_readonly("hi", &IntervalD::hi, "upper limit")
      .def_readonly("at_lo", &IntervalD::at_lo, "the ActiveConstraint at lo")
      .def_readonly("at_hi", &IntervalD::at_hi, "the ActiveConstraint at hi")
      .def("contains", [](const IntervalD& i, double x) { return i.contains(x); }, "x"_a,
           "Whether x lies in the open interval: lo < x < hi.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "x : float\n"
           "    The value (b4, or theta0_fin in rad).\n"
           "\n"
           "Returns\n"
           "-------\n"
           "bool\n"
           "    True when lo < x < hi.")
      .def(py::pickle(
          [](const IntervalD& i) { return py::make_tuple(i.empty, i.lo, i.hi, active_state(i.at_lo), active_state(i.at_hi)); },
          [](const py::tuple& t) {
            IntervalD i;
            i.empty = t[0].cast<bool>();
            i.lo = t[1].cast<double>();
            i.hi = t[2].cast<double>();
            i.at_lo = active_of(t[3]);
            i.at_hi = active_of(t[4]);
            return i;
          }))
      .def("__repr__", [](const IntervalD& i) {
        return "Interval(lo=" + fmt(i.lo, "%.10g") + ", hi=" + fmt(i.hi, "%.10g") + ", at_lo=" + active_repr(i.at_lo) +
               ", at_hi=" + active_repr(i.at_hi) + ")";
      });

  py::class_<ReachEndD>(m, "ReachEnd",
                        "One end of the reachable attitude interval: the attitude, a b4 that (just) reaches it, and the\n"
                        "two constraints that meet there (lower and upper end of the b4 window).")
      .def_readonly("theta0", &ReachEndD::theta0, "theta0_fin at this end, rad")
      .def_readonly("b4", &ReachEndD::b4, "b4 (the first free coefficient for degree > 4) that reaches it")
      .def_readonly("lower", &ReachEndD::lower, "ActiveConstraint bounding b4 from below")
      .def_readonly("upper", &ReachEndD::upper, "ActiveConstraint bounding b4 from above")
      .def(py::pickle([](const ReachEndD& e) { return end_state(e); }, [](const py::tuple& t) { return end_of(t); }))
      .def("__repr__", [](const ReachEndD& e) {
        return "ReachEnd(theta0=" + fmt(e.theta0, "%.10g") + ", b4=" + fmt(e.b4, "%.10g") + ", lower=" +
               active_repr(e.lower) + ", upper=" + active_repr(e.upper) + ")";
      });

  py::class_<ReachD>(m, "Reachability",
                     "The reachable final attitudes theta0_fin of one maneuver (open interval (lo, hi), rad) for given\n"
                     "start and final joint angles, and the single-segment physical bound (bound_lo, bound_hi).")
      .def_readonly("lo", &ReachD::lo, "smallest reachable theta0_fin (limit), rad")
      .def_readonly("hi", &ReachD::hi, "largest reachable theta0_fin (limit), rad")
      .def_readonly("at_lo", &ReachD::at_lo, "ReachEnd at lo")
      .def_readonly("at_hi", &ReachD::at_hi, "ReachEnd at hi")
      .def_readonly("bound_lo", &ReachD::bound_lo,
                    "physical bound of any single monotone segment in w (any degree of u(w)): u_fin - u_in =\n"
                    "-int v dw with |h| < 1 in Eq. 31; lower end, rad")
      .def_readonly("bound_hi", &ReachD::bound_hi, "upper end of the physical bound, rad")
      .def(py::pickle(
          [](const ReachD& r) {
            return py::make_tuple(r.empty, r.lo, r.hi, end_state(r.at_lo), end_state(r.at_hi), r.bound_lo, r.bound_hi);
          },
          [](const py::tuple& t) {
            ReachD r;
            r.empty = t[0].cast<bool>();
            r.lo = t[1].cast<double>();
            r.hi = t[2].cast<double>();
            r.at_lo = end_of(t[3]);
            r.at_hi = end_of(t[4]);
            r.bound_lo = t[5].cast<double>();
            r.bound_hi = t[6].cast<double>();
            return r;
          }))
      .def("__repr__", [](const ReachD& r) {
        return "Reachability(lo=" + fmt(r.lo, "%.10g") + ", hi=" + fmt(r.hi, "%.10g") + ", bound_lo=" +
               fmt(r.bound_lo, "%.10g") + ", bound_hi=" + fmt(r.bound_hi, "%.10g") + ")";
      });

  // General mount point (general_planner.hpp): the v-domain condition is exact, the fold / sheet checks sampled.
  using GLimD = ffplan::GeneralLimitAt<double>;
  using GB4D = ffplan::GeneralB4Interval<double>;
  using GRID = ffplan::GeneralReachInterval<double>;
  auto v_kind = [](ffplan::GeneralLimit k) { return k == ffplan::GeneralLimit::VMax || k == ffplan::GeneralLimit::VMin; };
  auto glim_repr = [v_kind](const GLimD& a) {
    std::string s = std::string("GeneralLimit(kind='") + ffplan::to_string(a.kind) + "'";
    if (v_kind(a.kind)) s += ", w=" + fmt(a.w, "%.10g");
    return s + ")";
  };
  py::class_<GLimD>(m, "GeneralLimit",
                    "What limits an end of a feasible set of the general-mount planner (r0 > 0): kind 'v=rho_max^2' or\n"
                    "'v=rho_min^2' (v = -du/dw reaches the annulus edge at the path point w = arg Z), 'fold' (the joint\n"
                    "path would cross a fold of the transform), 'other_sheet' (the continuation ends on another solution than\n"
                    "theta_fin), 'endpoint' (the goal itself is on a fold, on the other sheet, at |Z| = 0 or has arg Z = w_in),\n"
                    "'w_branch' (w_fin jumps by 2 pi), 'b4_min' / 'b4_max' (the bound on b4 given), 'solver' or 'none'.")
      .def_property_readonly("kind", [](const GLimD& a) { return std::string(ffplan::to_string(a.kind)); },
                             "'v=rho_max^2', 'v=rho_min^2', 'fold', 'other_sheet', 'endpoint', 'w_branch', 'b4_min', 'b4_max',\n"
                             "'solver' or 'none'")
      .def_property_readonly("w", [v_kind](const GLimD& a) { return v_kind(a.kind) ? a.w : std::nan(""); },
                             "w = arg Z (rad) where v reaches the annulus edge; nan for the other kinds")
      .def("__repr__", glim_repr);

  py::class_<GB4D>(m, "GeneralB4Interval",
                   "Feasible b4 of the general-mount planner (r0 > 0) for one goal: (lo, hi) the contiguous interval, around the\n"
                   "best of the sampled b4, whose plans pass the fold and sheet checks (ends refined by bisection);\n"
                   "(v_lo, v_hi) the exact open interval keeping v(w) inside the annulus (a necessary condition).")
      .def_readonly("lo", &GB4D::lo, "lower end of the fold-checked interval")
      .def_readonly("hi", &GB4D::hi, "upper end of the fold-checked interval")
      .def_readonly("at_lo", &GB4D::at_lo, "the GeneralLimit met just below lo")
      .def_readonly("at_hi", &GB4D::at_hi, "the GeneralLimit met just above hi")
      .def_readonly("v_lo", &GB4D::v_lo, "lower end of the exact v-domain interval")
      .def_readonly("v_hi", &GB4D::v_hi, "upper end of the exact v-domain interval")
      .def_readonly("v_at_lo", &GB4D::v_at_lo, "the GeneralLimit (v edge or b4 bound) at v_lo")
      .def_readonly("v_at_hi", &GB4D::v_at_hi, "the GeneralLimit at v_hi")
      .def_readonly("samples_ok", &GB4D::samples_ok, "how many of the sampled b4 of the v-domain interval passed")
      .def_readonly("samples", &GB4D::samples, "how many b4 of the v-domain interval were sampled")
      .def("contains", [](const GB4D& i, double x) { return i.contains(x); }, "x"_a, "Whether x lies in the open interval: lo < x < hi.\n"
        "\n"
        "Parameters\n"
        "----------\n"
        "x : float\n"
        "    The value of b4.\n"
        "\n"
        "Returns\n"
        "-------\n"
        "bool\n"
        "    True when lo < x < hi.")
      .def("__repr__", [glim_repr](const GB4D& i) {
        return "GeneralB4Interval(lo=" + fmt(i.lo, "%.10g") + ", hi=" + fmt(i.hi, "%.10g") + ", at_lo=" + glim_repr(i.at_lo) +
               ", at_hi=" + glim_repr(i.at_hi) + ", v_lo=" + fmt(i.v_lo, "%.10g") + ", v_hi=" + fmt(i.v_hi, "%.10g") + ")";
      });

  py::class_<GRID>(m, "GeneralReachInterval",
                   "An open interval (lo, hi) of final attitudes theta0_fin (rad) of the general-mount planner, the\n"
                   "GeneralLimit met just outside each end, and a b4 that works at its midpoint.")
      .def_readonly("lo", &GRID::lo, "lower end, rad")
      .def_readonly("hi", &GRID::hi, "upper end, rad")
      .def_readonly("at_lo", &GRID::at_lo, "the GeneralLimit just below lo")
      .def_readonly("at_hi", &GRID::at_hi, "the GeneralLimit just above hi")
      .def_readonly("b4_mid", &GRID::b4_mid, "a b4 that plans the midpoint (v-domain midpoint for the v-only set)")
      .def("__repr__", [glim_repr](const GRID& i) {
        return "GeneralReachInterval(lo=" + fmt(i.lo, "%.10g") + ", hi=" + fmt(i.hi, "%.10g") + ", at_lo=" +
               glim_repr(i.at_lo) + ", at_hi=" + glim_repr(i.at_hi) + ")";
      });

  py::class_<GeneralReachPy>(m, "GeneralReachability",
                             "Reachable final attitudes theta0_fin (rad) of the general-mount planner (r0 > 0) for given start and\n"
                             "final joint angles. The set need not be an interval: `intervals` are the components that pass the\n"
                             "fold and sheet checks (an inner approximation: b4 and theta0_fin are sampled), `v_intervals` those\n"
                             "where some b4 keeps v in the annulus (exact per point; a necessary condition). lo, hi: the widest\n"
                             "checked component.")
      .def_readonly("lo", &GeneralReachPy::lo, "lower end of the widest checked component, rad")
      .def_readonly("hi", &GeneralReachPy::hi, "upper end of the widest checked component, rad")
      .def_readonly("at_lo", &GeneralReachPy::at_lo, "the GeneralLimit just below lo")
      .def_readonly("at_hi", &GeneralReachPy::at_hi, "the GeneralLimit just above hi")
      .def_readonly("intervals", &GeneralReachPy::intervals, "the fold / sheet-checked components, a list of GeneralReachInterval")
      .def_readonly("v_intervals", &GeneralReachPy::v_intervals,
                    "the v-domain components (necessary condition), a list of GeneralReachInterval")
      .def_readonly("truncated", &GeneralReachPy::truncated, "more components were found than are reported (4 per set)")
      .def_readonly("scan_lo", &GeneralReachPy::scan_lo, "the theta0_fin range scanned, lower end, rad")
      .def_readonly("scan_hi", &GeneralReachPy::scan_hi, "upper end of the scanned range, rad")
      .def_readonly("n_grid", &GeneralReachPy::n_grid, "number of grid points of the scan")
      .def("__repr__", [](const GeneralReachPy& r) {
        return "GeneralReachability(lo=" + fmt(r.lo, "%.10g") + ", hi=" + fmt(r.hi, "%.10g") + ", " +
               std::to_string(py::len(r.intervals)) + " checked and " + std::to_string(py::len(r.v_intervals)) +
               " v-domain components)";
      });

  py::class_<AffineHD>(m, "AffineH",
                       "h(s) of Eq. 31 as an affine function of (theta0_fin, b4) for fixed start and final joint angles:\n"
                       "h(s) = h0(s) + hx(s) theta0_fin + hb(s) b4, s = (w - w_in) / (w_fin - w_in) in [0, 1].\n"
                       "Polynomials as coefficient arrays in increasing powers of s.")
      .def_property_readonly("h0", [](const AffineHD& a) { return poly_numpy(a.h0); }, "h with theta0_fin = 0, b4 = 0")
      .def_property_readonly("hx", [](const AffineHD& a) { return poly_numpy(a.hx); }, "d h / d theta0_fin, 1/rad")
      .def_property_readonly("hb", [](const AffineHD& a) { return poly_numpy(a.hb); }, "d h / d b4")
      .def_readonly("w_in", &AffineHD::w_in, "w = theta1 at the start, rad (Eq. 25c)")
      .def_readonly("w_fin", &AffineHD::w_fin, "w at the goal, rad")
      .def_readonly("u_in", &AffineHD::u_in, "u at the start (Eq. 25a)")
      .def_readonly("u_fin0", &AffineHD::u_fin0, "u at the goal with theta0_fin = 0 (u_fin = alpha0 theta0_fin + u_fin0)")
      .def_property_readonly("alpha", [](const AffineHD& a) {
        const double x[4] = {a.alpha.alpha0, a.alpha.alpha1, a.alpha.alpha2, a.alpha.alpha3};
        return to_numpy(x, 4); }, "alpha0..alpha3 of Eq. 22, kg m^2")
      .def("__call__",
           [](const AffineHD& a, ArrayLike s_obj, double theta0_fin, double b4) -> FloatOrArray {
             const Values s = as_values(s_obj, "s");
             check(ffplan::check_angles(Eigen::Matrix<double, 1, 1>(theta0_fin)));
             if (!std::isfinite(b4) || !(std::fabs(b4) <= 1e300))
               raise_core(g_ffplan_error, ErrorCode::ShapeNotFinite, "b4 must be finite; got " + fmt(b4, "%.17g"));
             auto eval = [&](py::ssize_t i) {
               const double x = s.at(i);
               const double h = ffplan::detail::h_at(a, theta0_fin)(x) + a.hb(x) * b4;
               if (!std::isfinite(h))
                 raise_core(g_ffplan_error, ErrorCode::ShapeNotFinite,
                            "h(s) overflows for b4 = " + fmt(b4, "%.17g") + " (a value this large has no meaning here)");
               return h;
             };
             if (s.single) return py::float_(eval(0));
             py::array_t<double> out(s.n);
             for (py::ssize_t i = 0; i < s.n; ++i) out.mutable_data()[i] = eval(i);
             return std::move(out);
           },
           "s"_a, "theta0_fin"_a, "b4"_a, "h(s) (Eq. 31) at s (scalar or (N,)) for the given theta0_fin (rad) and b4: h0 + hx (theta0_fin - x_ref) +\n"
           "hb b4. Raises FfplanError for non-finite or out-of-range arguments (never returns NaN).")
      .def_readonly("x_ref", &AffineHD::x_ref, "theta0_in, rad: hx multiplies theta0_fin - x_ref");

  m.def(
      "single_segment_bound",
      [](const Params& p, ArrayLike theta_in_obj, Float t1_obj, Float t2_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const double t1 = scalar_arg(t1_obj, "theta1_fin"), t2 = scalar_arg(t2_obj, "theta2_fin");
        const IntervalD iv = value_or_raise(ffplan::single_segment_bound(p, th_in, t1, t2));
        return py::make_tuple(iv.lo, iv.hi);
      },
      "params"_a, "theta_in"_a, "theta1_fin"_a, "theta2_fin"_a,
      "The physical limit (lo, hi) of theta0_fin for any single monotone rest-to-rest segment (CM mount).\n"
      "\n"
      "Along the segment w = theta1 moves monotonically from theta_in[1] to theta1_fin, whatever the degree of\n"
      "u(w): u_fin - u_in = -int v dw with |h| < 1 gives an open interval of width\n"
      "4 alpha3 |w_fin - w_in| / alpha0.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot (r0 = 0).\n"
      "theta_in : array_like, shape (3,)\n"
      "    Start absolute angles, rad.\n"
      "theta1_fin, theta2_fin : float\n"
      "    Final absolute joint angles, rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "tuple of float\n"
      "    (lo, hi), rad.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    MountNotAtCM, JointDoesNotMove, ...");

  m.def(
      "affine_h",
      [](const Params& p, ArrayLike theta_in_obj, Float t1_obj, Float t2_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const double t1 = scalar_arg(t1_obj, "theta1_fin"), t2 = scalar_arg(t2_obj, "theta2_fin");
        return value_or_raise(ffplan::affine_h(p, th_in, t1, t2));  // Eqs. 25, 30, 31
      },
      "params"_a, "theta_in"_a, "theta1_fin"_a, "theta2_fin"_a,
      "h(s) of Eq. 31 as an affine function of theta0_fin and b4 (Eq. 30 solved for the quartic of Eq. 28).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot (r0 = 0).\n"
      "theta_in : array_like, shape (3,)\n"
      "    Start absolute angles, rad.\n"
      "theta1_fin, theta2_fin : float\n"
      "    Final absolute joint angles, rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "AffineH\n"
      "    h(s) = h0 + hx (theta0_fin - x_ref) + hb b4; call it as h(s, theta0_fin, b4).\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    The planner's input errors (MountNotAtCM, JointDoesNotMove, ...).");

  m.def(
      "b4_interval",
      [](const Params& p, ArrayLike theta_in_obj, ArrayLike theta_fin_obj, OptPairLike bounds_obj) -> B4Result {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
        const BoundsD b = bounds_arg(bounds_obj);
        if (!cm_mount(p)) {
          ffplan::Result<ffplan::GeneralB4Interval<double>> r;
          {
            py::gil_scoped_release release;
            r = ffplan::b4_interval_general(p, th_in, th_fin, b);
          }
          const auto& iv = value_or_raise(r);
          if (iv.empty) return py::none();
          return py::cast(iv);
        }
        const IntervalD iv = value_or_raise(ffplan::b4_interval(p, th_in, th_fin, b));  // Eqs. 27, 31
        if (iv.empty) return py::none();
        return py::cast(iv);
      },
      "params"_a, "theta_in"_a, "theta_fin"_a, "b4_bounds"_a = py::none(),
      "The open interval of b4 for which the quartic u(w) of Eq. 28 gives a feasible plan of this goal.\n"
      "\n"
      "r0 = 0: |h(w)| < 1 on the whole path (Eq. 27, h of Eq. 31), decided exactly (h is affine in b4; the ends\n"
      "are extremes of rational functions, from polynomial roots).\n"
      "r0 > 0: v(w) inside the annulus, exactly (v_lo, v_hi), and the fold / sheet checks of the joint path, by\n"
      "planning at 33 b4 of that interval and bisecting the ends of the longest passing run (lo, hi); the\n"
      "v-domain interval must be bounded when no sampled b4 passes (give b4_bounds).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta_in, theta_fin : array_like, shape (3,)\n"
      "    Start and goal absolute angles, rad.\n"
      "b4_bounds : tuple of float, optional\n"
      "    (lo, hi) to search in; None: unbounded.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "Interval or GeneralB4Interval or None\n"
      "    An Interval (r0 = 0) or a GeneralB4Interval (r0 > 0); None when no b4 works.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    BoundsInvalid, MountNotAtCM, JointDoesNotMove, ...");

  m.def(
      "reachable_attitudes",
      [](const Params& p, ArrayLike theta_in_obj, Float t1_obj, Float t2_obj, OptPairLike bounds_obj,
         Int degree_obj) -> ReachResult {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const double t1 = scalar_arg(t1_obj, "theta1_fin"), t2 = scalar_arg(t2_obj, "theta2_fin");
        const BoundsD b = bounds_arg(bounds_obj);
        const int degree = degree_arg(degree_obj);
        if (!cm_mount(p)) {
          if (degree != 4)
            throw py::value_error("degree > 4 (reachability of u(w) with more free coefficients) is only available for "
                                  "the CM mount (r0 = 0); for r0 > 0 use degree 4");
          return general_reach_py(p, th_in, t1, t2, b);
        }
        ffplan::Result<ReachD> r;
        {
          py::gil_scoped_release release;
          r = ffplan::reachable_attitudes_degree(p, th_in, t1, t2, degree, b);
        }
        const ReachD& R = value_or_raise(r);
        if (R.empty) return py::none();
        return py::cast(R);
      },
      "params"_a, "theta_in"_a, "theta1_fin"_a, "theta2_fin"_a, "b4_bounds"_a = py::make_tuple(-100.0, 100.0),
      "degree"_a = 4,
      "The interval of final spacecraft attitudes theta0_fin reachable from theta_in with the given final joints.\n"
      "\n"
      "A plan with u(w) of the given degree (4: the paper's Eq. 28; up to 11), |h(w)| < 1 on the whole path\n"
      "(Eq. 27, h of Eq. 31) and b4 within b4_bounds. Exact: for degree 4 by bisection on the concave width of\n"
      "the b4 interval, for higher degrees by a semi-infinite LP (exchange method).\n"
      "r0 > 0 (degree 4 only): the general-mount planner; the set need not be an interval. The v-domain\n"
      "condition (v(w) in the annulus) is decided exactly at 384 theta0_fin spanning every |w_fin - w_in| <= pi,\n"
      "the fold / sheet checks by planning at a few b4 of each v-slice; component ends by bisection.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta_in : array_like, shape (3,)\n"
      "    Start absolute angles, rad.\n"
      "theta1_fin, theta2_fin : float\n"
      "    Final absolute joint angles, rad.\n"
      "b4_bounds : tuple of float, optional\n"
      "    (lo, hi) for b4; default (-100, 100), the scan range of Section IV; None: unbounded.\n"
      "degree : int, default 4\n"
      "    Degree of u(w), 4 to 11 (r0 > 0: 4 only).\n"
      "\n"
      "Returns\n"
      "-------\n"
      "Reachability or GeneralReachability or None\n"
      "    A Reachability (r0 = 0: the active constraints at each end and the single-segment physical bound) or a\n"
      "    GeneralReachability (r0 > 0: both sets, the limit at every end); None when empty.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    BoundsInvalid, MountNotAtCM, JointDoesNotMove, SolverFailure, ...\n"
      "ValueError\n"
      "    degree > 4 with r0 > 0.");

  m.def(
      "max_margin_b4",
      [](const Params& p, ArrayLike theta_in_obj, ArrayLike theta_fin_obj, OptPairLike bounds_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
        const BoundsD b = bounds_arg(bounds_obj);
        const auto r = ffplan::max_margin_b4(p, th_in, th_fin, b);
        if (!r) raise_core(g_planning_error, r.code(), r.message());
        return py::make_tuple(r.value.b4, r.value.margin);
      },
      "params"_a, "theta_in"_a, "theta_fin"_a, "b4_bounds"_a = py::none(),
      "The b4 of the quartic u(w) (Eq. 28) that maximises the margin min_w (1 - |h(w)|) (Eqs. 27, 31).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta_in, theta_fin : array_like, shape (3,)\n"
      "    Start and goal absolute angles, rad.\n"
      "b4_bounds : tuple of float, optional\n"
      "    (lo, hi) for b4; None: unbounded.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "tuple of float\n"
      "    (b4, margin).\n"
      "\n"
      "Raises\n"
      "------\n"
      "PlanningError\n"
      "    Unreachable when no b4 keeps |h| < 1; the planner's input errors otherwise.");

  m.def(
      "max_margin_shape",
      [](const Params& p, ArrayLike theta_in_obj, ArrayLike theta_fin_obj, Int degree_obj,
         OptPairLike bounds_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
        const int degree = degree_arg(degree_obj);
        const BoundsD b = bounds_arg(bounds_obj);
        ffplan::Result<ffplan::ShapeChoice<double>> r;
        {
          py::gil_scoped_release release;
          r = ffplan::max_margin_shape(p, th_in, th_fin, degree, b);
        }
        if (!r) raise_core(g_planning_error, r.code(), r.message());
        return py::make_tuple(to_numpy(r.value.e, r.value.n_shape), r.value.margin);
      },
      "params"_a, "theta_in"_a, "theta_fin"_a, "degree"_a = 5, "b4_bounds"_a = py::none(),
      "The degree - 3 free coefficients of u(w) that maximise the margin (Eqs. 27, 31).\n"
      "\n"
      "Eq. 28 raised to the given degree (shape[0] is b4): for degree 4 the margin min_w (1 - |h(w)|); above, the\n"
      "weighted band |h| <= 1 - (1 - t) 4 s (1 - s) of an exchange-method LP. Pass shape to\n"
      "plan(..., degree=degree, shape=shape).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta_in, theta_fin : array_like, shape (3,)\n"
      "    Start and goal absolute angles, rad.\n"
      "degree : int, default 5\n"
      "    Degree of u(w), 4 to 11.\n"
      "b4_bounds : tuple of float, optional\n"
      "    (lo, hi) for b4; None: unbounded.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "shape : numpy.ndarray, shape (degree - 3,)\n"
      "    The coefficients.\n"
      "margin : float\n"
      "    The plain margin min_w (1 - |h(w)|) of that shape.\n"
      "\n"
      "Raises\n"
      "------\n"
      "PlanningError\n"
      "    Unreachable, SolverFailure, ...");
}

}  // namespace ffplan_py
