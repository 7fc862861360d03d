// ffplan._core: bindings of planner.
#include "convert.hpp"

#include <ffplan/limits.hpp>

namespace ffplan_py {

namespace {

// peaks(n_samples): the core's range [2, kMaxPeakSamples], checked here too so that the message names the value.
void check_peak_samples(int n_samples) {
  if (n_samples < 2 || n_samples > ffplan::kMaxPeakSamples)
    throw py::value_error("n_samples must be >= 2 and <= " + std::to_string(ffplan::kMaxPeakSamples) + "; got " +
                          std::to_string(n_samples));
}

// b4=1.0 as one object, so that plan() can tell an explicit b4 from the default when `shape` is given.
PyObject* g_b4_default = nullptr;

ffplan::MethodChoice method_arg(py::handle obj) {
  if (py::isinstance<py::str>(obj)) {
    const std::string s = obj.cast<std::string>();
    if (s == "auto") return ffplan::MethodChoice::Auto;
    if (s == "analytic") return ffplan::MethodChoice::Analytic;
    if (s == "numeric") return ffplan::MethodChoice::Numeric;
  }
  throw py::value_error("method must be 'auto', 'analytic' or 'numeric'; got " + std::string(py::repr(obj)));
}

// The core's refusal with the numbers of its diagnostics: where h (or v) leaves its domain on the refused path.
std::string refusal_message(const ffplan::Status& st, const ffplan::PlanReport<double>& rep) {
  std::string msg = st.message;
  const double deg = 180.0 / ffplan::pi<double>();
  if (st.code == ErrorCode::HOutOfRange && rep.has_h_range) {
    const auto& hr = rep.h_range;
    msg += "; on this path h ranges over [" + fmt(hr.min, "%.6g") + ", " + fmt(hr.max, "%.6g") +
           "] (min at w = theta1 = " + fmt(hr.arg_min * deg, "%.4g") + " deg, max at w = theta1 = " +
           fmt(hr.arg_max * deg, "%.4g") + " deg), but Eq. 27 needs -1 < h < 1";
  } else if (st.code == ErrorCode::HOutOfRange && rep.general.has_v_range) {
    const auto& vr = rep.general.v_range;
    msg += "; on this path v ranges over [" + fmt(vr.min) + ", " + fmt(vr.max) + "] kg m^2 (min at w = " +
           fmt(vr.arg_min * deg, "%.4g") + " deg, max at w = " + fmt(vr.arg_max * deg, "%.4g") +
           " deg), but the annulus is (" + fmt(rep.general.v_min) + ", " + fmt(rep.general.v_max) + ") kg m^2";
  } else if (st.code == ErrorCode::JointRangeViolated && rep.range_violation.joint >= 0) {
    const auto& rv = rep.range_violation;  // b4=None: the shape that comes closest; otherwise the plan's shape
    msg += std::string("; q") + (rv.joint == 0 ? "1" : "2") + " = " + fmt(rv.value, "%.6g") + " rad (" +
           fmt(rv.value * deg, "%.4g") + " deg) at t = " + fmt(rv.t, "%.6g") + " s is " +
           (rv.above ? "above its upper" : "below its lower") + " bound " + fmt(rv.bound, "%.6g") + " rad";
  }
  return msg;
}

// plan(): arguments to a PlanRequest, then the core's front door (plan_request.hpp) decides everything.
PlanResult plan_front_door(const Params& p, ArrayLike theta_in_obj, ArrayLike theta_fin_obj, OptFloat T_obj,
                           OptFloat b4_obj, Int degree_obj, OptArrayLike shape_obj, MethodName method_obj,
                           double min_margin, OptLimits limits_obj) {
  ffplan::PlanRequest<double> rq;
  rq.method = method_arg(method_obj);
  rq.theta_in = vec3_arg(theta_in_obj, "theta_in");
  rq.theta_fin = vec3_arg(theta_fin_obj, "theta_fin");
  const ffplan::Limits<double>* limits = nullptr;
  if (!limits_obj.is_none()) {
    if (!py::isinstance<ffplan::Limits<double>>(limits_obj))
      throw py::type_error("limits must be an ffplan.Limits or None; got " +
                           std::string(py::str(py::type::of(limits_obj).attr("__name__"))));
    limits = &limits_obj.cast<const ffplan::Limits<double>&>();
    rq.limits = *limits;  // its joint ranges: b4=None chooses the best shape within them, others are checked
  }
  if (T_obj.is_none() && !limits)
    throw py::value_error("T=None (the shortest duration) needs limits=ffplan.Limits(...); otherwise give T in seconds");
  // The path does not depend on T: with T=None it is planned at 10 s, then re-timed to the shortest T.
  rq.T = T_obj.is_none() ? 10.0 : scalar_arg(T_obj, "T");
  rq.degree = degree_arg(degree_obj);
  rq.min_margin = min_margin;
  const int n_shape = rq.degree - 3;
  const bool b4_given = !b4_obj.is(py::handle(g_b4_default));
  if (rq.method == ffplan::MethodChoice::Numeric) {
    if (!shape_obj.is_none() || rq.degree != 4 || b4_given)
      throw py::value_error("b4, degree and shape describe u(w) of the analytic planner; method='numeric' plans the "
                            "joint path directly (quintic + Legendre shape terms) and takes none of them");
  } else if (!shape_obj.is_none()) {
    DArray a = as_float_array(shape_obj, "shape", "(degree - 3,)");
    if (a.ndim() != 1 || a.shape(0) != n_shape)
      throw py::value_error("shape must have shape (degree - 3,) = (" + std::to_string(n_shape) + ",) for degree " +
                            std::to_string(rq.degree) + " (shape[0] is b4); got shape " + shape_str(a));
    if (b4_obj.is_none())
      throw py::value_error("b4=None (choose the coefficients by maximum margin) and shape cannot both be given");
    if (b4_given && scalar_arg(b4_obj, "b4") != a.data()[0])
      throw py::value_error("b4 = " + fmt(scalar_arg(b4_obj, "b4")) + " disagrees with shape[0] = " + fmt(a.data()[0]) +
                            ": shape[0] is b4; give one of them");
    rq.shape_mode = ffplan::ShapeMode::Given;
    for (int i = 0; i < n_shape; ++i) rq.shape[i] = a.data()[i];
  } else if (!b4_obj.is_none()) {
    rq.shape_mode = ffplan::ShapeMode::Given;
    rq.shape[0] = scalar_arg(b4_obj, "b4");  // (b4, 0, ..., 0); the default 1 for every mount (the paper's example)
  }
  ffplan::PlanReport<double> rep;
  ffplan::Result<ffplan::AnyPlan<double>> r;
  {
    py::gil_scoped_release release;
    const auto model = ffplan::make_model(p);
    r = model ? ffplan::plan(model.value, rq, &rep) : ffplan::forward_error<ffplan::AnyPlan<double>>(model.status);
  }
  if (!r) {
    std::string msg = refusal_message(r.status, rep);
    if (rep.fell_back)
      msg = std::string("the analytic planner refused (") + ffplan::to_string(rep.fallback_code) + ": " +
            refusal_message(ffplan::Status::error(rep.fallback_code, rep.fallback_message), rep) +
            ") and the numeric fallback failed: " + msg;
    raise_status(g_planning_error, r.status, msg, &p);
  }
  if (limits) {  // the shortest quintic within the limits (T=None), or a check of the given T against them
    ffplan::RangeViolation<double> where;
    ffplan::Status st;
    {
      py::gil_scoped_release release;
      if (r.value.is_cm) {
        const auto md = ffplan::minimum_duration(r.value.cm, *limits, &where);
        st = md.status;
        if (md && T_obj.is_none()) r.value.cm = md.value.plan;
        else if (md && md.value.T > rq.T) st = ffplan::Status::error(ErrorCode::DurationInvalid,
            "the given T is shorter than the shortest duration within the limits (see ffplan.minimum_duration)");
      } else {
        const auto md = ffplan::minimum_duration(r.value.general, *limits, &where);
        st = md.status;
        if (md && T_obj.is_none()) r.value.general = md.value.plan;
        else if (md && md.value.T > rq.T) st = ffplan::Status::error(ErrorCode::DurationInvalid,
            "the given T is shorter than the shortest duration within the limits (see ffplan.minimum_duration)");
      }
    }
    if (!st) raise_status(g_planning_error, st, st.message);
  }
  if (r.value.is_cm) return py::cast(r.value.cm);
  std::string why;
  if (rep.fell_back) why = refusal_message(ffplan::Status::error(rep.fallback_code, rep.fallback_message), rep);
  return py::cast(GeneralPlanPy(r.value.general, rep.fell_back ? rep.fallback_code : ErrorCode::Ok, why));
}

}  // namespace

// The docstring of Plan.peaks and GeneralPlan.peaks (the same call on either plan).
constexpr const char* kPeaksDoc =
    "Peak |q_dot|, |theta0_dot| and |tau| (Eq. 1) over uniform samples of the plan.\n"
    "\n"
    "Parameters\n"
    "----------\n"
    "n_samples : int, default 2001\n"
    "    Number of uniform times on [0, T]; in [2, 1000000].\n"
    "\n"
    "Returns\n"
    "-------\n"
    "Peaks\n"
    "    The peak magnitudes.\n"
    "\n"
    "Raises\n"
    "------\n"
    "ValueError\n"
    "    When n_samples is outside [2, 1000000].";

void bind_general_plan(py::module_& m) {
  using GP = GeneralPlanPy;
  // Analytic-only (a) and numeric-only (n) attributes are None on the other kind of plan.
  auto a_float = [](double GeneralPlanD::*f) {
    return [f](const GP& g) -> py::object { return g.analytic() ? py::object(py::float_(g.pl.*f)) : py::object(py::none()); };
  };
  py::class_<GP>(m, "GeneralPlan",
                 "A planned rest-to-rest maneuver for any mount point r0 >= 0 (docs/general_mount.md), made by plan() for\n"
                 "r0 > 0 (or method='numeric'). method 'analytic': the scheme of Eqs. 17, 28-30 with the corrected Eq. 19\n"
                 "(u = sum e_k theta_k, v = |Z|^2, w = arg Z): w = f(t) the quintic (Eq. 17a), u = g(w) the quartic with\n"
                 "free b4, v = -g'(w) (Eq. 17c) strictly inside the annulus (exact), the joint path by Newton continuation\n"
                 "on 256 knots with fold and sheet checks. method 'numeric': q(t) = quintic + Legendre shape terms with\n"
                 "theta0(T) = theta0_fin by quadrature of Eq. 3. Same interface as Plan where meaningful; attributes of\n"
                 "the other method are None.")
      .def_property_readonly("method", [](const GP& g) { return std::string(ffplan::to_string(g.pl.method)); },
                             "'analytic' or 'numeric': which planner made this plan")
      .def_property_readonly("fallback", [](const GP& g) -> py::object {
             if (g.fallback_code == ErrorCode::Ok) return py::none();
             return py::str(std::string(ffplan::to_string(g.fallback_code)) + ": " + g.fallback_message); },
           "with method='auto': why the analytic planner refused ('Code: message') before the numeric one made\n"
           "this plan; None when no fallback happened")
      .def_property_readonly("fallback_code", [](const GP& g) -> py::object {
             return g.fallback_code == ErrorCode::Ok ? py::object(py::none()) : error_code_member(g.fallback_code); },
           "the ErrorCode of the analytic planner's refusal (see fallback), or None")
      .def_property_readonly("T", [](const GP& g) { return g.pl.T; }, "duration, s")
      .def_property_readonly("theta_in", [](const GP& g) { return to_numpy(g.pl.theta_in); }, "start angles, rad (3,)")
      .def_property_readonly("theta_fin", [](const GP& g) { return to_numpy(g.pl.theta_fin); }, "goal angles, rad (3,)")
      .def_property_readonly("params", [](const GP& g) { return g.pl.params; }, "the SystemParams planned for")
      .def_property_readonly("b4", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.b4())) : py::object(py::none()); },
           "analytic: the free coefficient of the bump b4 (w - w_in)^2 (w - w_fin)^2 in u(w) (as Eq. 28)")
      .def_property_readonly("shape", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(to_numpy(g.pl.shape, g.pl.n_shape)) : py::object(py::none()); },
           "analytic: the degree - 3 free coefficients of u(w) (shape[0] is b4), as Plan.shape")
      .def_property_readonly("degree", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::int_(3 + g.pl.n_shape)) : py::object(py::none()); },
           "analytic: degree of u(w) (4: the quartic of Eq. 28)")
      .def_property_readonly("margin", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.margin())) : py::object(py::none()); },
           "analytic: min over the path of 1 - |h|, h = (v - v_mid) / v_half: how far v stays inside the annulus\n"
           "(rho_min^2, rho_max^2) (exact; the analogue of Eq. 27)")
      .def_property_readonly("h_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_((g.pl.v_range.min - g.pl.v_mid) / g.pl.v_half)) : py::object(py::none()); },
           "analytic: exact min of h = (v - v_mid) / v_half on the path")
      .def_property_readonly("h_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_((g.pl.v_range.max - g.pl.v_mid) / g.pl.v_half)) : py::object(py::none()); },
           "analytic: exact max of h on the path")
      .def_property_readonly("h_in", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.h_s(0.0))) : py::object(py::none()); }, "analytic: h at the start")
      .def_property_readonly("h_fin", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.h_s(1.0))) : py::object(py::none()); }, "analytic: h at the goal")
      .def_property_readonly("v_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.min)) : py::object(py::none()); },
           "analytic: exact min of v = -du/dw (Eq. 17c) on the path, kg m^2")
      .def_property_readonly("v_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.max)) : py::object(py::none()); },
           "analytic: exact max of v on the path, kg m^2")
      .def_property_readonly("w_at_v_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_min)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where v (and h) is smallest")
      .def_property_readonly("w_at_v_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_max)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where v (and h) is largest")
      .def_property_readonly("w_at_h_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_min)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where h is smallest (as Plan.w_at_h_min; equal to w_at_v_min)")
      .def_property_readonly("w_at_h_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_max)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where h is largest")
      .def_property_readonly("v_annulus", [](const GP& g) -> py::object {
             if (!g.pl.has_transform) return py::none();
             return py::make_tuple(g.pl.c.v_min(), g.pl.c.v_max()); },
           "(rho_min^2, rho_max^2), kg m^2: the range of v = |Z|^2 over all configurations (None if the transform\n"
           "is degenerate)")
      .def_property_readonly("g", [](const GP& g) -> py::object {
             if (!g.pl.has_transform) return py::none();
             const double x[3] = {g.pl.c.g0, g.pl.c.g1, g.pl.c.g2};
             return to_numpy(x, 3); },
           "virtual-manipulator lengths g0, g1, g2 (Z = sum g_k e^{i theta_k}), sqrt(kg) m")
      .def_property_readonly("e", [](const GP& g) -> py::object {
             if (!g.pl.has_transform) return py::none();
             const double x[3] = {g.pl.c.e0, g.pl.c.e1, g.pl.c.e2};
             return to_numpy(x, 3); },
           "coefficients e0, e1, e2 of u = sum e_k theta_k, kg m^2")
      .def_property_readonly("w_in", a_float(&GeneralPlanD::w_in), "analytic: w = arg Z at the start, in (-pi, pi], rad")
      .def_property_readonly("w_fin", a_float(&GeneralPlanD::w_fin),
                             "analytic: w at the goal: the representative of arg Z(theta_fin) closest to w_in, rad")
      .def_property_readonly("uvw_in", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::make_tuple(g.pl.u_in, g.pl.v_in, g.pl.w_in)) : py::object(py::none()); },
           "analytic: (u, v, w) at the start")
      .def_property_readonly("uvw_fin", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::make_tuple(g.pl.u_fin, g.pl.v_fin, g.pl.w_fin)) : py::object(py::none()); },
           "analytic: (u, v, w) at the goal")
      .def_property_readonly("sheet", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::int_(g.pl.det_sign)) : py::object(py::none()); },
           "analytic: sign of det d(u, X, Y)/dtheta on the sheet followed (+1 or -1; the analogue of Plan.branch)")
      .def_property_readonly("knots", [](const GP& g) {
             py::array_t<double> out(std::vector<py::ssize_t>{ffplan::kGeneralKnots, 3});
             for (int k = 0; k < ffplan::kGeneralKnots; ++k)
               for (int j = 0; j < 3; ++j) out.mutable_data()[3 * k + j] = g.pl.knots[k](j);
             return out; },
           "theta (rad) at the K = 256 stored knots, shape (K, 3): s_k = k / (K - 1) with s = (w - w_in) / (w_fin -\n"
           "w_in) (analytic: the continuation grid) or s = t / T (numeric)")
      .def_property_readonly("min_fold_distance", a_float(&GeneralPlanD::min_fold_distance),
                             "analytic: smallest distance from a fold (sigma_min / sigma_max of the scaled d(u, X, Y)/dtheta,\n"
                             "0 on a fold) met along the path")
      .def_property_readonly("max_knot_jump", a_float(&GeneralPlanD::max_knot_jump),
                             "analytic: largest |theta_k - theta_{k-1}|_inf between knots, rad")
      .def_property_readonly("end_mismatch", a_float(&GeneralPlanD::end_mismatch),
                             "analytic: |theta(last knot) - theta_fin|_inf of the continuation before snapping, rad")
      .def_property_readonly("coefficients", [](const GP& g) -> py::object {
             if (g.analytic()) return py::none();
             const int n = g.pl.n_numeric;
             py::array_t<double> out(std::vector<py::ssize_t>{2, n});
             for (int i = 0; i < 2; ++i)
               for (int j = 0; j < n; ++j) out.mutable_data()[n * i + j] = g.pl.coef[i][j];
             return std::move(out); },
           "numeric: shape coefficients c_ij (rad), shape (2, n): q_i(s) = q_i_in + (q_i_fin - q_i_in) sigma(s) +\n"
           "sum_j c_ij 64 s^3 (1 - s)^3 P_j(2 s - 1), s = t / T")
      .def_property_readonly("residual", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::none()) : py::object(py::float_(g.pl.residual)); },
           "numeric: theta0(T) - theta0_fin from the quadrature of Eq. 3, rad")
      .def_property_readonly("iterations", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::none()) : py::object(py::int_(g.pl.iterations)); },
           "numeric: Gauss-Newton iterations used")
      .def("peaks", [](const GP& g, int n_samples) {
             check_peak_samples(n_samples);
             return value_or_raise(ffplan::peaks_general(g.pl, n_samples)); },
           "n_samples"_a = 2001, kPeaksDoc)
      .def("sample", [](const GP& g, ArrayLike t) { return sample_plan(g.pl, t); }, "t"_a,
           "The state at times t: angles, rates, accelerations, torques and the transformed coordinates.\n"
           "\n"
           "analytic: Newton on (u, Re Z, Im Z) and the exact rate equations; numeric: the joint polynomials and\n"
           "Eq. 3. Torques by Eq. 1; u, v, w = arg Z and h = (v - v_mid) / v_half.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "t : float or array_like, shape (N,)\n"
           "    Times, s; clamped to [0, T].\n"
           "\n"
           "Returns\n"
           "-------\n"
           "Trajectory\n"
           "    Arrays with a leading N axis (dropped for a scalar t).\n"
           "\n"
           "Raises\n"
           "------\n"
           "ValueError\n"
           "    When t is not a finite scalar or 1-d array.")
      .def_property_readonly("low_margin", [](const GP& g) {
             return g.analytic() && g.pl.margin() < ffplan::kLowMarginWarning; },
           "analytic: True when margin < 1e-3 (v close to the annulus edge: large rates and torques)")
      .def(py::pickle(
          [](const GP& g) {
            py::object shape = g.analytic() ? py::object(to_numpy(g.pl.shape, g.pl.n_shape)) : py::object(py::none());
            return py::make_tuple(g.pl.params, to_numpy(g.pl.theta_in), to_numpy(g.pl.theta_fin), g.pl.T,
                                  std::string(ffplan::to_string(g.pl.method)), shape, g.pl.w_turns,
                                  std::string(ffplan::to_string(g.fallback_code)), g.fallback_message);
          },
          [](const py::tuple& t) {
            if (t.size() != 9) throw py::value_error("GeneralPlan: bad pickle state");
            const Params prm = t[0].cast<Params>();
            const V3 a = vec3_arg(t[1], "theta_in"), b = vec3_arg(t[2], "theta_fin");
            const double T = t[3].cast<double>();
            ffplan::Result<GeneralPlanD> r;
            if (t[4].cast<std::string>() == "numeric") {
              r = ffplan::plan_numeric(prm, a, b, T);
            } else {
              const DArray e = as_float_array(t[5], "shape", "(degree - 3,)");
              r = ffplan::plan_general_with_shape(prm, a, b, T, e.data(), static_cast<int>(e.size()), t[6].cast<int>());
            }
            ErrorCode fb = ErrorCode::Ok;
            const std::string name = t[7].cast<std::string>();
            for (int c = 0; c < ffplan::kErrorCodeCount; ++c)
              if (name == ffplan::to_string(static_cast<ErrorCode>(c))) fb = static_cast<ErrorCode>(c);
            return GP(value_or_raise(r), fb, t[8].cast<std::string>());
          }))
      .def("__repr__", &general_plan_repr);
}

void bind_planner(py::module_& m) {
  using Peaks = ffplan::PlanPeaks<double>;
  py::class_<Peaks>(m, "Peaks", "Peak magnitudes over a maneuver (from uniform samples of the analytic state).")
      .def(py::pickle([](const Peaks& p) { return py::make_tuple(p.q_dot(0), p.q_dot(1), p.theta0_dot, p.tau(0), p.tau(1)); },
                      [](const py::tuple& t) {
                        Peaks p;
                        p.q_dot << t[0].cast<double>(), t[1].cast<double>();
                        p.theta0_dot = t[2].cast<double>();
                        p.tau << t[3].cast<double>(), t[4].cast<double>();
                        return p;
                      }))
      .def_property_readonly("q_dot", [](const Peaks& p) { return to_numpy(p.q_dot); }, "max |q1_dot|, |q2_dot|, rad/s")
      .def_property_readonly("theta0_dot", [](const Peaks& p) { return p.theta0_dot; }, "max |theta0_dot|, rad/s")
      .def_property_readonly("tau", [](const Peaks& p) { return to_numpy(p.tau); }, "max |tau_1|, |tau_2|, N m (Eq. 1)")
      .def("__repr__", [](const Peaks& p) {
        return "Peaks(q_dot=(" + fmt(p.q_dot(0)) + ", " + fmt(p.q_dot(1)) + "), theta0_dot=" + fmt(p.theta0_dot) +
               ", tau=(" + fmt(p.tau(0)) + ", " + fmt(p.tau(1)) + "))";
      });

  py::class_<Trajectory>(m, "Trajectory",
                         "A plan sampled at times t (Plan.sample): arrays with a leading N axis (dropped for a scalar t).\n"
                         "Attribute and mapping access: traj.theta or traj['theta']; keys(), as_dict().")
      .def_readonly("t", &Trajectory::t, "times, s (N,)")
      .def_readonly("theta", &Trajectory::theta, "absolute angles theta0, theta1, theta2, rad (N, 3)")
      .def_readonly("theta_dot", &Trajectory::theta_dot, "absolute rates, rad/s (N, 3)")
      .def_readonly("theta_ddot", &Trajectory::theta_ddot, "absolute accelerations, rad/s^2 (N, 3)")
      .def_readonly("q", &Trajectory::q, "relative joint angles q1 = theta1 - theta0, q2 = theta2 - theta1, rad (N, 2)")
      .def_readonly("q_dot", &Trajectory::q_dot, "joint rates, rad/s (N, 2)")
      .def_readonly("q_ddot", &Trajectory::q_ddot, "joint accelerations, rad/s^2 (N, 2)")
      .def_readonly("tau", &Trajectory::tau, "joint torques tau_1 (upper arm), tau_2 (forearm), N m (Eq. 1) (N, 2)")
      .def_readonly("u", &Trajectory::u, "u of Eq. 25a (Plan) or sum e_k theta_k (GeneralPlan), kg m^2 rad (N,)")
      .def_readonly("v", &Trajectory::v, "v = -du/dw (Eqs. 17c, 29); for a GeneralPlan v = |Z|^2, kg m^2 (N,)")
      .def_readonly("w", &Trajectory::w, "w = theta1 (Eq. 25c; Plan) or w = arg Z (GeneralPlan), rad (N,)")
      .def_readonly("h", &Trajectory::h,
                    "h = cos(theta1 - theta2) (Eq. 31; Plan) or (v - v_mid) / v_half over the annulus (GeneralPlan) (N,)")
      .def_static("keys", []() { return std::vector<std::string>(Trajectory::keys().begin(), Trajectory::keys().end()); },
                  "The field names, in order.\n"
                  "\n"
                  "Returns\n"
                  "-------\n"
                  "list of str\n"
                  "    t, theta, theta_dot, theta_ddot, q, q_dot, q_ddot, tau, u, v, w, h.")
      .def("as_dict", &Trajectory::as_dict, "The fields as a dict.\n"
        "\n"
        "Returns\n"
        "-------\n"
        "dict of str to numpy.ndarray\n"
        "    One entry per key of keys().")
      .def("__getitem__", &Trajectory::get, "key"_a)
      .def("__contains__",
           [](const Trajectory&, const std::string& key) {
             for (const char* k : Trajectory::keys())
               if (key == k) return true;
             return false;
           },
           "key"_a)
      .def("__iter__", [](const Trajectory&) { return py::iter(py::list(py::cast(Trajectory::keys()))); })
      .def("__len__", [](const Trajectory&) { return Trajectory::keys().size(); })
      .def(py::pickle(
          [](const Trajectory& tr) {
            py::list l;
            for (const char* k : Trajectory::keys()) l.append(tr.get(k));
            return py::tuple(l);
          },
          [](const py::tuple& t) {
            if (t.size() != Trajectory::keys().size()) throw py::value_error("Trajectory: bad pickle state");
            return Trajectory{t[0], t[1], t[2], t[3], t[4], t[5], t[6], t[7], t[8], t[9], t[10], t[11]};
          }))
      .def("__repr__", [](const Trajectory& tr) {
        return "Trajectory(" + std::to_string(py::array(tr.t).size()) + " samples; keys: t, theta, "
               "theta_dot, theta_ddot, q, q_dot, q_ddot, tau, u, v, w, h)";
      });

  py::class_<PlanD>(m, "Plan",
                    "A planned rest-to-rest maneuver of the CM-mounted arm (Section III.B): w = theta1 follows a quintic\n"
                    "rest-to-rest law w = f(t) (Eq. 17a), u = sum b_i w^i (Eq. 28) meets the end conditions (Eq. 30),\n"
                    "v = -du/dw, and the angles follow from the inverse transform (Eq. 26). Made by ffplan.plan().")
      .def_property_readonly("b", [](const PlanD& p) { return to_numpy(p.b.c, p.b.n); },
                             "coefficients b_0..b_n of u(w) = sum b_i w^i (Eq. 28; n = degree, degree + 1 entries;\n"
                             "b_0..b_3 from Eq. 30), w in rad")
      .def_property_readonly("shape", [](const PlanD& p) { return to_numpy(p.shape, p.n_shape); },
                             "the free coefficients e_0..e_{degree-4} (degree - 3 entries; e_0 = b_4 of Eq. 28): u(w) is\n"
                             "the cubic Hermite solution of Eq. 30 plus (w - w_in)^2 (w - w_fin)^2 sum_k e_k (w - w_mid)^k")
      .def_property_readonly("b4", &PlanD::b4, "the free coefficient b_4 of Eq. 28")
      .def_property_readonly("degree", &PlanD::degree, "degree of u(w) (4 for the paper's Eq. 28; up to 11)")
      .def_property_readonly("T", [](const PlanD& p) { return p.T; }, "duration, s")
      .def_property_readonly("theta_in", [](const PlanD& p) { return to_numpy(p.theta_in); }, "start angles, rad (3,)")
      .def_property_readonly("theta_fin", [](const PlanD& p) { return to_numpy(p.theta_fin); }, "goal angles, rad (3,)")
      .def_property_readonly("branch", [](const PlanD& p) { return p.branch.sign; },
                             "inverse branch (Eq. 26c): +1 when sin(theta2 - theta1) >= 0, -1 for the mirror pose")
      .def_property_readonly("turns", [](const PlanD& p) { return p.branch.turns; },
                             "whole turns of theta2 - theta1 on the branch (Eq. 26c)")
      .def_property_readonly("h_min", [](const PlanD& p) { return p.h_range.min; }, "exact min of h(w) on the path (Eqs. 31-33)")
      .def_property_readonly("h_max", [](const PlanD& p) { return p.h_range.max; }, "exact max of h(w) on the path (Eqs. 31-33)")
      .def_property_readonly("w_at_h_min", [](const PlanD& p) { return p.h_range.arg_min; }, "w = theta1 (rad) where h is smallest")
      .def_property_readonly("w_at_h_max", [](const PlanD& p) { return p.h_range.arg_max; }, "w = theta1 (rad) where h is largest")
      .def_property_readonly("h_in", [](const PlanD& p) { return p.h_s(0.0); }, "h at the start, cos(theta1 - theta2) (Eq. 31)")
      .def_property_readonly("h_fin", [](const PlanD& p) { return p.h_s(1.0); }, "h at the goal, cos(theta1 - theta2) (Eq. 31)")
      .def_property_readonly("margin", &PlanD::margin, "min over the path of 1 - |h(w)|: distance from Eq. 27's boundary")
      .def_property_readonly("alpha", [](const PlanD& p) {
        const double x[4] = {p.alpha.alpha0, p.alpha.alpha1, p.alpha.alpha2, p.alpha.alpha3};
        return to_numpy(x, 4); }, "alpha0..alpha3 of Eq. 22, kg m^2")
      .def_property_readonly("uvw_in", [](const PlanD& p) { return py::make_tuple(p.u_in, p.v_in, p.w_in); },
                             "(u, v, w) at the start (Eq. 25)")
      .def_property_readonly("uvw_fin", [](const PlanD& p) { return py::make_tuple(p.u_fin, p.v_fin, p.w_fin); },
                             "(u, v, w) at the goal (Eq. 25)")
      .def_property_readonly("params", [](const PlanD& p) { return p.params; }, "the SystemParams planned for")
      .def("peaks", [](const PlanD& p, int n_samples) {
             check_peak_samples(n_samples);
             return value_or_raise(ffplan::peaks(p, n_samples)); },
           "n_samples"_a = 2001, kPeaksDoc)
      .def("sample", &sample_plan<PlanD>, "t"_a,
           "The analytic state at times t: angles, rates, accelerations, torques and u, v, w, h.\n"
           "\n"
           "Angles, rates and accelerations by Eq. 26 with the chain rule through Eqs. 17a and 28; torques by Eq. 1.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "t : float or array_like, shape (N,)\n"
           "    Times, s; clamped to [0, T].\n"
           "\n"
           "Returns\n"
           "-------\n"
           "Trajectory\n"
           "    Arrays with a leading N axis (dropped for a scalar t).\n"
           "\n"
           "Raises\n"
           "------\n"
           "ValueError\n"
           "    When t is not a finite scalar or 1-d array.")
      .def_property_readonly("low_margin", [](const PlanD& p) { return p.margin() < ffplan::kLowMarginWarning; },
                             "True when margin < 1e-3: the arm passes close to stretched or folded, where rates and\n"
                             "torques grow like 1/sqrt(margin); plan(..., min_margin=...) refuses such plans")
      .def(py::pickle(
          // A plan is its recipe: the core rebuilds it exactly (the planner is deterministic).
          [](const PlanD& p) {
            return py::make_tuple(p.params, to_numpy(p.theta_in), to_numpy(p.theta_fin), p.T, to_numpy(p.shape, p.n_shape));
          },
          [](const py::tuple& t) {
            if (t.size() != 5) throw py::value_error("Plan: bad pickle state");
            const Params prm = t[0].cast<Params>();
            const DArray e = as_float_array(t[4], "shape", "(degree - 3,)");
            return value_or_raise(ffplan::plan_with_shape(prm, vec3_arg(t[1], "theta_in"), vec3_arg(t[2], "theta_fin"),
                                                          t[3].cast<double>(), e.data(), static_cast<int>(e.size())));
          }))
      .def("__repr__", &plan_repr);

  bind_general_plan(m);

  g_b4_default = py::float_(1.0).release().ptr();
  m.def("plan", &plan_front_door, "params"_a, "theta_in"_a, "theta_fin"_a, "T"_a,
        py::arg_v("b4", py::reinterpret_borrow<py::object>(g_b4_default), "1.0"), "degree"_a = 4,
        "shape"_a = py::none(), "method"_a = "auto", py::kw_only(), "min_margin"_a = 0.0, "limits"_a = py::none(),
        "Plans the rest-to-rest maneuver from theta_in to theta_fin (absolute angles) in T seconds.\n"
        "\n"
        "r0 = 0 (arm on the spacecraft CM; method 'auto' or 'analytic'): the polynomial u(w) of Eq. 28 (free\n"
        "coefficient b4) with the transform of Eq. 25; feasibility |h(w)| < 1 on the whole path (Eq. 27) is decided\n"
        "exactly (Eqs. 31-33). Returns a Plan.\n"
        "\n"
        "r0 > 0 (any mount point): returns a GeneralPlan. method='analytic': the same scheme (Eqs. 17, 28-30) with\n"
        "the corrected Eq. 19 (u = sum e_k theta_k, v = |Z|^2, w = arg Z): v(w) inside the annulus is exact, the\n"
        "joint path comes from Newton continuation with fold and sheet checks. b4=None (degree 4 only) takes the b4\n"
        "of maximum margin min (1 - |h|), h = (v - v_mid) / v_half, inside the fold-checked interval of\n"
        "b4_interval() (h is affine in b4, so the margin is concave and its maximiser is exact), at least 5 % of the\n"
        "interval's width from its ends, which are fold crossings; not simply the interval's midpoint, which can sit\n"
        "close to the annulus edge when the interval is lopsided (the midpoint is used only if the sampled fold\n"
        "check refuses the best-margin b4). method='numeric': the joint path q = quintic + Legendre shape terms with\n"
        "theta0(T) = theta0_fin by quadrature of Eq. 3 (any r0; takes no b4, degree or shape). method='auto': analytic\n"
        "first; when it refuses the goal (HOutOfRange, SingularJacobian, GoalOnOtherSheet, Unreachable, ...) the\n"
        "numeric planner, and the plan says so (plan.method == 'numeric', plan.fallback gives the analytic refusal).\n"
        "\n"
        "Every plan ends at theta_fin within 1e-9 rad (checked by the core; GoalMissed otherwise).\n"
        "\n"
        "Parameters\n"
        "----------\n"
        "params : SystemParams\n"
        "    The robot.\n"
        "theta_in, theta_fin : array_like, shape (3,)\n"
        "    Start and goal absolute angles (theta0, theta1, theta2), rad.\n"
        "T : float or None\n"
        "    Duration, s, > 0. None (with limits): the shortest quintic timing of the same path within the limits\n"
        "    (closed form from the scaling laws; ffplan.minimum_duration reports the active bound).\n"
        "b4 : float or None, default 1.0\n"
        "    The free coefficient of Eq. 28. None: choose the free coefficients by maximum margin: for degree 4 the\n"
        "    b4 maximising min_w (1 - |h(w)|); for degree > 4 the largest weighted band\n"
        "    |h| <= 1 - (1 - t) 4 s (1 - s) (s = (w - w_in) / (w_fin - w_in)), which the fixed end values never limit,\n"
        "    so plan.margin may then be below the quartic's best. With b4 given, degree > 4 and no shape, the\n"
        "    coefficients are (b4, 0, ..., 0).\n"
        "degree : int, default 4\n"
        "    Degree of u(w), 4 (the paper's quartic) to 11: degree - 3 free coefficients, the first being b4.\n"
        "shape : array_like, shape (degree - 3,), optional\n"
        "    All free coefficients (shape[0] is b4; the rest multiply (w - w_mid)^k bumps).\n"
        "method : {'auto', 'analytic', 'numeric'}, default 'auto'\n"
        "    Which planner (see above).\n"
        "min_margin : float, default 0.0\n"
        "    Refuse (PlanningError MarginTooSmall) a plan whose margin min(1 - |h|) is below it. Plans with a\n"
        "    margin below 1e-3 carry plan.low_margin = True (rates and torques grow like 1/sqrt(margin)).\n"
        "limits : Limits, optional\n"
        "    Actuator limits: with T=None the shortest duration within them; with T given, T and the joint ranges\n"
        "    are checked against them. With q_range and b4=None (r0 = 0): the shape of largest margin whose path\n"
        "    keeps q1, q2 in range (q2 exactly, as a band on h; q1 by sampling and a search, docs/limits.md);\n"
        "    PlanningError JointRangeViolated with the joint, time and value of the closest shape when none does.\n"
        "    Other plans are checked against q_range.\n"
        "\n"
        "Returns\n"
        "-------\n"
        "Plan or GeneralPlan\n"
        "    A Plan for r0 = 0 (analytic), a GeneralPlan otherwise.\n"
        "\n"
        "Raises\n"
        "------\n"
        "PlanningError\n"
        "    A ValueError; .code is an ErrorCode, the message the core's: when the goal cannot be planned\n"
        "    (HOutOfRange for the given coefficients, Unreachable when no coefficients exist, MarginTooSmall,\n"
        "    DurationInvalid when T is shorter than the limits allow, ...).\n"
        "ValueError\n"
        "    For bad arguments (shapes, non-finite values, method not 'auto', 'analytic' or 'numeric', b4 and\n"
        "    shape disagreeing, T=None without limits).");
}

}  // namespace ffplan_py
