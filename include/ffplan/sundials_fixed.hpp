/// @file sundials_fixed.hpp
/// @brief A fixed-size serial N_Vector and a one-evaluation corrector for CVODE (used by verify.hpp and
/// simulate.hpp; links SUNDIALS through ffplan::verify).
///
/// Why: the verifier's systems have 1 to 10 states. For vectors that short, CVODE's time goes into the
/// calls around each vector operation, not into arithmetic, so the operations here are plain loops over
/// a compile-time length that the compiler unrolls. The vectors are allocated when CVODE clones them
/// (at CVodeInit, once per integrator), never during a step.
#pragma once

#include <cmath>
#include <limits>
#include <new>

#include <sundials/sundials_nonlinearsolver.h>
#include <sundials/sundials_nvector.h>
#include <sundials/sundials_types.h>

namespace ffplan {
namespace detail {

// The N_Vector: content is an array of N sunrealtype. Every operation CVODE, its fixed-point solver and
// CVodeGetDky use is implemented (the optional ones too, so CVODE never falls back to one call per term).
template <int N>
struct FixedNVector {
  static_assert(N >= 1, "a vector has at least one component");
  struct Content {
    sunrealtype d[N];
  };
  static sunrealtype* D(N_Vector v) { return static_cast<Content*>(v->content)->d; }

  static N_Vector_ID id(N_Vector) { return SUNDIALS_NVEC_CUSTOM; }
  static N_Vector clone_empty(N_Vector w) {
    N_Vector v = N_VNewEmpty(w->sunctx);
    if (!v) return nullptr;
    if (N_VCopyOps(w, v) != 0) {
      N_VFreeEmpty(v);
      return nullptr;
    }
    return v;
  }
  static N_Vector clone(N_Vector w) {
    N_Vector v = clone_empty(w);
    if (!v) return nullptr;
    v->content = new (std::nothrow) Content{};
    if (!v->content) {
      N_VFreeEmpty(v);
      return nullptr;
    }
    return v;
  }
  static void destroy(N_Vector v) {
    if (!v) return;
    delete static_cast<Content*>(v->content);
    v->content = nullptr;
    N_VFreeEmpty(v);
  }
  static void space(N_Vector, sunindextype* lrw, sunindextype* liw) {
    *lrw = N;
    *liw = 0;
  }
  static sunrealtype* array(N_Vector v) { return D(v); }
  static sunindextype length(N_Vector) { return N; }

  static void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
    const sunrealtype *X = D(x), *Y = D(y);
    sunrealtype* Z = D(z);
    for (int i = 0; i < N; ++i) Z[i] = a * X[i] + b * Y[i];
  }
  static void constant(sunrealtype c, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = c;
  }
  static void prod(N_Vector x, N_Vector y, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = D(x)[i] * D(y)[i];
  }
  static void div(N_Vector x, N_Vector y, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = D(x)[i] / D(y)[i];
  }
  static void scale(sunrealtype c, N_Vector x, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = c * D(x)[i];
  }
  static void abs(N_Vector x, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = std::fabs(D(x)[i]);
  }
  static void inv(N_Vector x, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = sunrealtype(1) / D(x)[i];
  }
  static void add_const(N_Vector x, sunrealtype b, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = D(x)[i] + b;
  }
  static sunrealtype dot(N_Vector x, N_Vector y) {
    sunrealtype s = 0;
    for (int i = 0; i < N; ++i) s += D(x)[i] * D(y)[i];
    return s;
  }
  static sunrealtype max_norm(N_Vector x) {
    sunrealtype m = 0;
    for (int i = 0; i < N; ++i) m = std::fmax(m, std::fabs(D(x)[i]));
    return m;
  }
  static sunrealtype wsqr_sum(N_Vector x, N_Vector w) {
    sunrealtype s = 0;
    for (int i = 0; i < N; ++i) {
      const sunrealtype p = D(x)[i] * D(w)[i];
      s += p * p;
    }
    return s;
  }
  static sunrealtype wsqr_sum_mask(N_Vector x, N_Vector w, N_Vector id) {
    sunrealtype s = 0;
    for (int i = 0; i < N; ++i)
      if (D(id)[i] > 0) {
        const sunrealtype p = D(x)[i] * D(w)[i];
        s += p * p;
      }
    return s;
  }
  static sunrealtype wrms(N_Vector x, N_Vector w) { return std::sqrt(wsqr_sum(x, w) / N); }
  static sunrealtype wrms_mask(N_Vector x, N_Vector w, N_Vector id) { return std::sqrt(wsqr_sum_mask(x, w, id) / N); }
  static sunrealtype min(N_Vector x) {
    sunrealtype m = D(x)[0];
    for (int i = 1; i < N; ++i) m = std::fmin(m, D(x)[i]);
    return m;
  }
  static sunrealtype wl2(N_Vector x, N_Vector w) { return std::sqrt(wsqr_sum(x, w)); }
  static sunrealtype l1(N_Vector x) {
    sunrealtype s = 0;
    for (int i = 0; i < N; ++i) s += std::fabs(D(x)[i]);
    return s;
  }
  static void compare(sunrealtype c, N_Vector x, N_Vector z) {
    for (int i = 0; i < N; ++i) D(z)[i] = std::fabs(D(x)[i]) >= c ? sunrealtype(1) : sunrealtype(0);
  }
  static sunbooleantype inv_test(N_Vector x, N_Vector z) {
    sunbooleantype ok = SUNTRUE;
    for (int i = 0; i < N; ++i) {
      if (D(x)[i] == 0)
        ok = SUNFALSE;
      else
        D(z)[i] = sunrealtype(1) / D(x)[i];
    }
    return ok;
  }
  static sunbooleantype constr_mask(N_Vector c, N_Vector x, N_Vector m) {
    sunbooleantype ok = SUNTRUE;
    for (int i = 0; i < N; ++i) {
      const sunrealtype ci = D(c)[i], xi = D(x)[i];
      const bool bad = (std::fabs(ci) > sunrealtype(1.5) && xi * ci <= 0) ||
                       (std::fabs(ci) > sunrealtype(0.5) && xi * ci < 0);
      D(m)[i] = bad ? sunrealtype(1) : sunrealtype(0);
      if (bad) ok = SUNFALSE;
    }
    return ok;
  }
  static sunrealtype min_quotient(N_Vector num, N_Vector den) {
    sunrealtype m = std::numeric_limits<sunrealtype>::max();
    for (int i = 0; i < N; ++i)
      if (D(den)[i] != 0) m = std::fmin(m, D(num)[i] / D(den)[i]);
    return m;
  }
  // Fused operations: one call for a whole linear combination.
  // cppcheck-suppress constParameter ; the signature is SUNDIALS' (N_Vector_Ops::nvlinearcombination)
  static int linear_combination(int nv, sunrealtype* c, N_Vector* X, N_Vector z) {
    sunrealtype acc[N];
    for (int i = 0; i < N; ++i) acc[i] = c[0] * D(X[0])[i];
    for (int j = 1; j < nv; ++j)
      for (int i = 0; i < N; ++i) acc[i] += c[j] * D(X[j])[i];
    for (int i = 0; i < N; ++i) D(z)[i] = acc[i];
    return 0;
  }
  // cppcheck-suppress constParameter ; the signature is SUNDIALS' (N_Vector_Ops::nvscaleaddmulti)
  static int scale_add_multi(int nv, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < N; ++i) D(Z[j])[i] = a[j] * D(x)[i] + D(Y[j])[i];
    return 0;
  }
  static int dot_prod_multi(int nv, N_Vector x, N_Vector* Y, sunrealtype* d) {
    for (int j = 0; j < nv; ++j) d[j] = dot(x, Y[j]);
    return 0;
  }
  static int linear_sum_array(int nv, sunrealtype a, N_Vector* X, sunrealtype b, N_Vector* Y, N_Vector* Z) {
    for (int j = 0; j < nv; ++j) linear_sum(a, X[j], b, Y[j], Z[j]);
    return 0;
  }
  static int scale_array(int nv, sunrealtype* c, N_Vector* X, N_Vector* Z) {
    for (int j = 0; j < nv; ++j) scale(c[j], X[j], Z[j]);
    return 0;
  }
  static int const_array(int nv, sunrealtype c, N_Vector* Z) {
    for (int j = 0; j < nv; ++j) constant(c, Z[j]);
    return 0;
  }
  static int wrms_array(int nv, N_Vector* X, N_Vector* W, sunrealtype* m) {
    for (int j = 0; j < nv; ++j) m[j] = wrms(X[j], W[j]);
    return 0;
  }

  // A new vector of N components (zero) in ctx, or nullptr when out of memory.
  static N_Vector make(SUNContext ctx) {
    N_Vector v = N_VNewEmpty(ctx);
    if (!v) return nullptr;
    N_Vector_Ops o = v->ops;
    o->nvgetvectorid = id;
    o->nvclone = clone;
    o->nvcloneempty = clone_empty;
    o->nvdestroy = destroy;
    o->nvspace = space;
    o->nvgetarraypointer = array;
    o->nvgetlength = length;
    o->nvlinearsum = linear_sum;
    o->nvconst = constant;
    o->nvprod = prod;
    o->nvdiv = div;
    o->nvscale = scale;
    o->nvabs = abs;
    o->nvinv = inv;
    o->nvaddconst = add_const;
    o->nvdotprod = dot;
    o->nvmaxnorm = max_norm;
    o->nvwrmsnorm = wrms;
    o->nvwrmsnormmask = wrms_mask;
    o->nvmin = min;
    o->nvwl2norm = wl2;
    o->nvl1norm = l1;
    o->nvcompare = compare;
    o->nvinvtest = inv_test;
    o->nvconstrmask = constr_mask;
    o->nvminquotient = min_quotient;
    o->nvlinearcombination = linear_combination;
    o->nvscaleaddmulti = scale_add_multi;
    o->nvdotprodmulti = dot_prod_multi;
    o->nvlinearsumvectorarray = linear_sum_array;
    o->nvscalevectorarray = scale_array;
    o->nvconstvectorarray = const_array;
    o->nvwrmsnormvectorarray = wrms_array;
    o->nvdotprodlocal = dot;
    o->nvmaxnormlocal = max_norm;
    o->nvminlocal = min;
    o->nvl1normlocal = l1;
    o->nvinvtestlocal = inv_test;
    o->nvconstrmasklocal = constr_mask;
    o->nvminquotientlocal = min_quotient;
    o->nvwsqrsumlocal = wsqr_sum;
    o->nvwsqrsummasklocal = wsqr_sum_mask;
    v->content = new (std::nothrow) Content{};
    if (!v->content) {
      N_VFreeEmpty(v);
      return nullptr;
    }
    return v;
  }
};

// The corrector for a right-hand side that does not depend on y (y_dot = f(t): a quadrature, as Eq. 3 along
// a given joint motion). CVODE's corrector equation for Adams is then y = y_pred + gamma (f(t_n) - y_pred'),
// whose fixed point one evaluation of the fixed-point map gives exactly; a second iteration, which CVODE's
// fixed-point solver takes whenever the first correction is above a tenth of the tolerance, changes nothing.
// The local error test, the step and the order selection stay CVODE's.
// Valid only when f ignores y: OdeIntegrator uses it for Rhs::TimeOnly.
struct OneEvaluationCorrector {
  SUNNonlinSolSysFn sys = nullptr;
  N_Vector g = nullptr;  // G(ycor), then copied into ycor

  static OneEvaluationCorrector* C(SUNNonlinearSolver S) { return static_cast<OneEvaluationCorrector*>(S->content); }
  static SUNNonlinearSolver_Type type(SUNNonlinearSolver) { return SUNNONLINEARSOLVER_FIXEDPOINT; }
  static int solve(SUNNonlinearSolver S, N_Vector, N_Vector ycor, N_Vector, sunrealtype, sunbooleantype, void* mem) {
    OneEvaluationCorrector& c = *C(S);
    const int r = c.sys(ycor, c.g, mem);  // g = G(ycor): CVODE's map, whatever ycor is (f ignores y)
    if (r != 0) return r;                 // CVODE's own codes: > 0 recoverable, < 0 not
    N_VScale(sunrealtype(1), c.g, ycor);
    return 0;
  }
  static int free_solver(SUNNonlinearSolver S) {
    if (!S) return 0;
    if (S->content) {
      if (C(S)->g) N_VDestroy(C(S)->g);
      delete C(S);
      S->content = nullptr;
    }
    SUNNonlinSolFreeEmpty(S);
    return 0;
  }
  static int set_sys(SUNNonlinearSolver S, SUNNonlinSolSysFn f) {
    C(S)->sys = f;
    return 0;
  }
  static int set_ctest(SUNNonlinearSolver, SUNNonlinSolConvTestFn, void*) { return 0; }  // nothing to test
  static int set_max_iters(SUNNonlinearSolver, int) { return 0; }
  static int num_iters(SUNNonlinearSolver, long* n) {  // CVODE reads this after each solve: iterations of that solve
    *n = 1;
    return 0;
  }
  static int cur_iter(SUNNonlinearSolver, int* m) {
    *m = 0;
    return 0;
  }
  static int conv_fails(SUNNonlinearSolver, long* n) {
    *n = 0;
    return 0;
  }

  // A corrector whose work vector is cloned from y, or nullptr when out of memory.
  static SUNNonlinearSolver make(N_Vector y, SUNContext ctx) {
    SUNNonlinearSolver S = SUNNonlinSolNewEmpty(ctx);
    if (!S) return nullptr;
    S->content = new (std::nothrow) OneEvaluationCorrector{};
    if (!S->content) {
      SUNNonlinSolFreeEmpty(S);
      return nullptr;
    }
    C(S)->g = N_VClone(y);
    if (!C(S)->g) {
      free_solver(S);
      return nullptr;
    }
    S->ops->gettype = type;
    S->ops->solve = solve;
    S->ops->free = free_solver;
    S->ops->setsysfn = set_sys;
    S->ops->setctestfn = set_ctest;
    S->ops->setmaxiters = set_max_iters;
    S->ops->getnumiters = num_iters;
    S->ops->getcuriter = cur_iter;
    S->ops->getnumconvfails = conv_fails;
    return S;
  }
};

}  // namespace detail
}  // namespace ffplan
