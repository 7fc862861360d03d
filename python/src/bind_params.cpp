// ffplan._core: bindings of params.
#include "convert.hpp"

namespace ffplan_py {

void bind_params(py::module_& m) {
  py::class_<Params>(m, "SystemParams",
                     "Masses, inertias and lengths of the planar spacecraft (body 0) + 2-link arm (bodies 1, 2)\n"
                     "of the paper's Fig. 1, SI units. l_i: joint i to the CM of body i; r_i: CM of body i to\n"
                     "joint i+1 (r0: spacecraft CM to joint 1; r0 = 0 is the CM mount of Section III.B).\n"
                     "Immutable; validated on construction (ValueError / FfplanError naming the field).")
      .def(py::init([](ArrayLike m, ArrayLike I, ArrayLike l, ArrayLike r) { return make_params(m, I, l, r); }),
           "m"_a, "I"_a, "l"_a, "r"_a,
           "The parameters of one robot, validated.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "m : array_like, shape (3,)\n"
           "    Masses m0 (spacecraft), m1 (upper arm), m2 (forearm), kg; > 0.\n"
           "I : array_like, shape (3,)\n"
           "    Inertias I0, I1, I2 about each body's CM, kg m^2; > 0.\n"
           "l : array_like, shape (3,)\n"
           "    l_i: joint i to the CM of body i, m; >= 0 (l0 is unused).\n"
           "r : array_like, shape (3,)\n"
           "    r_i: CM of body i to joint i+1, m; >= 0 (r0 = 0: the CM mount; r2 is unused).\n"
           "\n"
           "Raises\n"
           "------\n"
           "FfplanError\n"
           "    A ValueError naming the first invalid field, e.g. 'm1 (upper-arm mass) must be > 0'.")
      .def_static("paper_example", &Params::paper_example, "The parameters of the paper's Table 1 (r0 = 0).\n"
        "\n"
        "Returns\n"
        "-------\n"
        "SystemParams\n"
        "    SystemParams(m=(40, 4, 3), I=(1.667, 0.333, 0.25), l=(0.5, 0.5, 0.5), r=(0, 0.5, 0.5)), SI units.")
      .def_property_readonly("m", [](const Params& p) { return to_numpy(p.m); }, "masses m0, m1, m2, kg")
      .def_property_readonly("I", [](const Params& p) { return to_numpy(p.I); }, "inertias I0, I1, I2 about each CM, kg m^2")
      .def_property_readonly("l", [](const Params& p) { return to_numpy(p.l); }, "l0, l1, l2: joint i to CM of body i, m")
      .def_property_readonly("r", [](const Params& p) { return to_numpy(p.r); }, "r0, r1, r2: CM of body i to joint i+1, m")
      .def_property_readonly("total_mass", &Params::total_mass, "M = m0 + m1 + m2, kg")
      .def("__repr__",
           [](const Params& p) {
             return "SystemParams(m=" + tuple_str(p.m) + ", I=" + tuple_str(p.I) + ", l=" + tuple_str(p.l) +
                    ", r=" + tuple_str(p.r) + ")";
           })
      .def("__eq__",
           [](const Params& a, py::object other) {
             if (!py::isinstance<Params>(other)) return false;
             const Params& b = other.cast<const Params&>();
             return a.m == b.m && a.I == b.I && a.l == b.l && a.r == b.r;
           },
           "other"_a)
      .def("__hash__",
           [](const Params& p) {
             return py::hash(py::make_tuple(tuple_str(p.m), tuple_str(p.I), tuple_str(p.l), tuple_str(p.r)));
           })
      .def(py::pickle(
          [](const Params& p) { return py::make_tuple(to_numpy(p.m), to_numpy(p.I), to_numpy(p.l), to_numpy(p.r)); },
          [](py::tuple t) {
            if (t.size() != 4) throw py::value_error("SystemParams pickle state must have 4 entries");
            return make_params(t[0], t[1], t[2], t[3]);
          }));
}

}  // namespace ffplan_py
