// Joint ranges in the shape choice by maximum margin (margin.hpp, the front door of plan_request.hpp).
// Every expected number comes from brute force: grids of shapes, each path sampled every 1 ms (T = 1 s), with
// q1, q2 and the margin 1 - max |cos q2| (h = cos(theta1 - theta2), Eq. 31) taken from those samples, not from
// the code under test's range, band or margin computations.
#include <catch2/catch.hpp>

#include <cmath>

#include <ffplan/ffplan.hpp>

#include "support.hpp"

using namespace fftest;

namespace {

using LimitsD = ffplan::Limits<double>;

// A path sampled every 1 ms over T = 1 s: the extremes of q1, q2 and the margin 1 - max |cos q2|.
struct Sampled {
  bool ok = false;
  double q_min[2] = {1e300, 1e300}, q_max[2] = {-1e300, -1e300};
  double margin = 1;
};

template <class PlanT>
Sampled sample_plan(const PlanT& pl) {
  Sampled s;
  s.ok = true;
  const int n = static_cast<int>(std::lround(pl.T / 1e-3));
  for (int i = 0; i <= n; ++i) {
    const auto st = ffplan::evaluate(pl, pl.T * i / n);
    if (!st) return Sampled{};
    const Vec3& th = st.value.theta;
    const double q[2] = {th(1) - th(0), th(2) - th(1)};
    for (int j = 0; j < 2; ++j) {
      s.q_min[j] = std::min(s.q_min[j], q[j]);
      s.q_max[j] = std::max(s.q_max[j], q[j]);
    }
    s.margin = std::min(s.margin, 1.0 - std::fabs(std::cos(q[1])));
  }
  return s;
}

Sampled sample_shape(const Params& p, const Vec3& in, const Vec3& fin, const double* e, int n) {
  const auto pl = ffplan::plan_with_shape(p, in, fin, 1.0, e, n);
  if (!pl) return Sampled{};
  return sample_plan(pl.value);
}

bool in_range(const Sampled& s, const LimitsD& L, double tol = 0) {
  if (!s.ok) return false;
  for (int j = 0; j < 2; ++j)
    if (s.q_min[j] < L.q_lo(j) - tol || s.q_max[j] > L.q_hi(j) + tol) return false;
  return true;
}

// The best sampled margin among the shapes of a grid whose sampled q1, q2 stay in range, and the grid's
// resolution there: the largest margin change to a neighbouring grid point of the best.
struct GridBest {
  bool found = false;
  double margin = -1, res = 0;
  double e[2] = {0, 0};
};

GridBest grid_b4(const Params& p, const Vec3& in, const Vec3& fin, const LimitsD& L, double lo, double hi, int n) {
  GridBest g;
  int best = -1;
  std::vector<double> m(n + 1, -1.0);
  for (int i = 0; i <= n; ++i) {
    const double b = lo + (hi - lo) * i / n;
    const Sampled s = sample_shape(p, in, fin, &b, 1);
    if (!s.ok) continue;
    m[i] = s.margin;
    if (in_range(s, L) && s.margin > g.margin) {
      g.found = true;
      g.margin = s.margin;
      g.e[0] = b;
      best = i;
    }
  }
  if (best >= 0)
    for (int k : {best - 1, best + 1})
      if (k >= 0 && k <= n && m[k] >= 0) g.res = std::max(g.res, std::fabs(m[k] - m[best]));
  return g;
}

GridBest grid_deg5(const Params& p, const Vec3& in, const Vec3& fin, const LimitsD& L, double lo0, double hi0,
                   double lo1, double hi1, int n) {
  GridBest g;
  int bi = -1, bj = -1;
  std::vector<double> m((n + 1) * (n + 1), -1.0);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double e[2] = {lo0 + (hi0 - lo0) * i / n, lo1 + (hi1 - lo1) * j / n};
      const Sampled s = sample_shape(p, in, fin, e, 2);
      if (!s.ok) continue;
      m[i * (n + 1) + j] = s.margin;
      if (in_range(s, L) && s.margin > g.margin) {
        g.found = true;
        g.margin = s.margin;
        g.e[0] = e[0];
        g.e[1] = e[1];
        bi = i;
        bj = j;
      }
    }
  if (bi >= 0)
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj) {
        const int i = bi + di, j = bj + dj;
        if (i < 0 || j < 0 || i > n || j > n || m[i * (n + 1) + j] < 0) continue;
        g.res = std::max(g.res, std::fabs(m[i * (n + 1) + j] - m[bi * (n + 1) + bj]));
      }
  return g;
}

ffplan::Result<ffplan::AnyPlan<double>> front_door(const Vec3& in, const Vec3& fin, int degree, const LimitsD& L,
                                                   ffplan::PlanReport<double>* rep) {
  const auto model = ffplan::make_model(Params::paper_example());
  REQUIRE(model.ok());
  auto rq = ffplan::PlanRequest<double>::max_margin(in, fin, 1.0, degree);
  rq.limits = L;
  return ffplan::plan(model.value, rq, rep);
}

// Case Q1: q1 = theta1 - theta0 overshoots its end values (40 and 105 deg) inside the path; the free choice
// reaches 124.8 deg (brute force), its margin set by the end values on a flat top of b4 in about [-37, -5].
const Vec3 kInQ1 = Vec3(0, 40, 175) * kDeg;
const Vec3 kFinQ1 = Vec3(-30, 75, 120) * kDeg;

LimitsD q1_at_most(double deg) {
  LimitsD L;
  L.q_hi(0) = deg * kDeg;
  return L;
}

}  // namespace

TEST_CASE("q1 range, quartic: the choice matches a brute-force grid over b4", "[margin_ranges]") {
  const Params P = Params::paper_example();
  for (double hi_deg : {115.0, 110.0}) {
    CAPTURE(hi_deg);
    const LimitsD L = q1_at_most(hi_deg);
    // The free choice leaves the range (sampled independently).
    const auto free = ffplan::max_margin_b4(P, kInQ1, kFinQ1);
    REQUIRE(free.ok());
    CHECK_FALSE(in_range(sample_shape(P, kInQ1, kFinQ1, &free.value.b4, 1), L));
    ffplan::PlanReport<double> rep;
    const auto r = front_door(kInQ1, kFinQ1, 4, L, &rep);
    REQUIRE(r.ok());
    REQUIRE(r.value.is_cm);
    const Sampled s = sample_plan(r.value.cm);
    CHECK(in_range(s, L));
    const GridBest g = grid_b4(P, kInQ1, kFinQ1, L, -62.0, 18.0, 8000);  // step 0.01 in b4
    REQUIRE(g.found);
    INFO("planner b4 " << r.value.cm.b4() << " margin " << s.margin << "; grid b4 " << g.e[0] << " margin " << g.margin
                       << " (resolution " << g.res << ")");
    CHECK(std::fabs(s.margin - g.margin) <= g.res + 1e-6);
    CHECK(std::fabs(rep.margin - s.margin) < 1e-5);  // the report's exact margin against the 1 ms samples
    REQUIRE(rep.has_margin_free);
    CHECK(rep.margin_free >= rep.margin - 1e-12);
  }
  // |q1| <= 110 deg costs margin: 0.2929 (= 1 - cos 45 deg, the end values) without the range.
  ffplan::PlanReport<double> rep;
  REQUIRE(front_door(kInQ1, kFinQ1, 4, q1_at_most(110), &rep).ok());
  CHECK(rep.margin_free == Approx(1 - std::cos(45 * kDeg)).epsilon(1e-9));
  CHECK(rep.margin < rep.margin_free - 0.01);
}

TEST_CASE("q1 range, degree 5: the choice against a brute-force grid over (e0, e1)", "[margin_ranges]") {
  const Params P = Params::paper_example();
  const LimitsD L = q1_at_most(110);
  ffplan::PlanReport<double> rep;
  const auto r = front_door(kInQ1, kFinQ1, 5, L, &rep);
  REQUIRE(r.ok());
  const Sampled s = sample_plan(r.value.cm);
  CHECK(in_range(s, L));
  const GridBest g = grid_deg5(P, kInQ1, kFinQ1, L, -62.0, 18.0, -200.0, 150.0, 80);
  REQUIRE(g.found);
  INFO("planner e " << r.value.cm.shape[0] << ", " << r.value.cm.shape[1] << " margin " << s.margin << "; grid e "
                    << g.e[0] << ", " << g.e[1] << " margin " << g.margin << " (resolution " << g.res << ")");
  // Never below the brute force's best by more than its resolution (q1 is searched along one segment only).
  CHECK(s.margin >= g.margin - g.res - 1e-6);
}

TEST_CASE("no shape keeps q1 in range: JointRangeViolated on joint 1 with its time and value", "[margin_ranges]") {
  // The paper's example: q1 >= 170.7 deg somewhere on the path for every feasible b4 (brute force below).
  const Params P = Params::paper_example();
  const Vec3 in = Vec3(10, 40, 45) * kDeg, fin = Vec3(-45, 60, 70) * kDeg;
  LimitsD L;
  L.q_lo(0) = -150 * kDeg;
  L.q_hi(0) = 150 * kDeg;
  const GridBest g = grid_b4(P, in, fin, L, -109.0, 110.4, 400);
  CHECK_FALSE(g.found);
  for (int degree : {4, 5}) {
    CAPTURE(degree);
    ffplan::PlanReport<double> rep;
    const auto r = front_door(in, fin, degree, L, &rep);
    REQUIRE_FALSE(r.ok());
    CHECK(r.code() == ffplan::ErrorCode::JointRangeViolated);
    CHECK(r.status.index == 0);
    CHECK(rep.range_violation.joint == 0);
    CHECK(rep.range_violation.above);
    CHECK(rep.range_violation.value > 150 * kDeg);
    CHECK(rep.range_violation.bound == L.q_hi(0));
    CHECK(rep.range_violation.t > 0);
    CHECK(rep.range_violation.t < 1);
  }
}

TEST_CASE("q2 range: the band on h is exact; no feasible b4 refused on joint 2", "[margin_ranges]") {
  const Params P = Params::paper_example();
  // The paper's example: the free choice has q2 in [5, 155.34] deg; q2 at s = 1/2 does not depend on b4
  // (the b4 term of h vanishes there), so q2 <= 150 deg is infeasible for every b4.
  const Vec3 in = Vec3(10, 40, 45) * kDeg, fin = Vec3(-45, 60, 70) * kDeg;
  LimitsD L;
  L.q_hi(1) = 150 * kDeg;
  CHECK_FALSE(grid_b4(P, in, fin, L, -109.0, 110.4, 400).found);
  ffplan::PlanReport<double> rep;
  const auto r = front_door(in, fin, 4, L, &rep);
  REQUIRE_FALSE(r.ok());
  CHECK(r.code() == ffplan::ErrorCode::JointRangeViolated);
  CHECK(rep.range_violation.joint == 1);
  CHECK(rep.range_violation.value > 150 * kDeg);
  // q2 <= 160 deg: feasible, and the free choice (q2 up to 155.34 deg) already meets it: unchanged.
  L.q_hi(1) = 160 * kDeg;
  const auto r2 = front_door(in, fin, 4, L, &rep);
  REQUIRE(r2.ok());
  CHECK(in_range(sample_plan(r2.value.cm), L));
  CHECK(rep.margin == Approx(rep.margin_free).epsilon(1e-12));
}

TEST_CASE("q2 range binding: the quartic choice matches a brute-force grid over b4", "[margin_ranges]") {
  const Params P = Params::paper_example();
  // Case Q1 under q1 <= 110 deg (which needs b4 >= 1.317) and q2 <= 140 deg (which needs b4 <= 1.388): a window
  // of width 0.07 in b4, narrower than the search's steps; with q2 <= 138 deg no b4 is left.
  for (double q2_hi : {140.0, 138.0}) {
    LimitsD L = q1_at_most(110);
    L.q_hi(1) = q2_hi * kDeg;
    CAPTURE(q2_hi);
    const GridBest g = grid_b4(P, kInQ1, kFinQ1, L, -62.0, 18.0, 8000);
    ffplan::PlanReport<double> rep;
    const auto r = front_door(kInQ1, kFinQ1, 4, L, &rep);
    if (!g.found) {
      CHECK(q2_hi == 138.0);
      REQUIRE_FALSE(r.ok());
      CHECK(r.code() == ffplan::ErrorCode::JointRangeViolated);
      continue;
    }
    CHECK(q2_hi == 140.0);
    REQUIRE(r.ok());
    const Sampled s = sample_plan(r.value.cm);
    CHECK(in_range(s, L));
    INFO("planner b4 " << r.value.cm.b4() << " margin " << s.margin << "; grid b4 " << g.e[0] << " margin " << g.margin
                       << " (resolution " << g.res << ")");
    CHECK(std::fabs(s.margin - g.margin) <= g.res + 1e-6);
  }
}

TEST_CASE("q2 range alone: the free choice leaves it, the band keeps it, margin against the grid", "[margin_ranges]") {
  // q2 is 33.3 deg at the start, 71.9 at the end, and the same at s = 1/2 for every b4 (the b4 term of h vanishes
  // at s = 0, 1/2, 1); the free choice's margin is set by the start (1 - cos 33.3 deg) while q2 overshoots to
  // about 89 deg inside the path (brute force). So q2 <= 88, 87, 86 deg bind without costing margin, and
  // q2 <= 80 deg is infeasible (below q2 at s = 1/2).
  const Params P = Params::paper_example();
  const Vec3 in = Vec3(0, -79.0, -45.7) * kDeg, fin = Vec3(-184.5, -34.5, 37.4) * kDeg;
  const auto free = ffplan::max_margin_b4(P, in, fin);
  REQUIRE(free.ok());
  for (double q2_hi : {88.0, 87.0, 86.0, 80.0}) {
    CAPTURE(q2_hi);
    LimitsD L;
    L.q_hi(1) = q2_hi * kDeg;
    CHECK_FALSE(in_range(sample_shape(P, in, fin, &free.value.b4, 1), L));
    const GridBest g = grid_b4(P, in, fin, L, -15.7, 27.0, 8000);
    ffplan::PlanReport<double> rep;
    const auto r = front_door(in, fin, 4, L, &rep);
    if (!g.found) {
      CHECK(q2_hi == 80.0);
      REQUIRE_FALSE(r.ok());
      CHECK(r.code() == ffplan::ErrorCode::JointRangeViolated);
      CHECK(rep.range_violation.joint == 1);
      CHECK(rep.range_violation.value > L.q_hi(1));
      continue;
    }
    CHECK(q2_hi != 80.0);
    REQUIRE(r.ok());
    const Sampled s = sample_plan(r.value.cm);
    CHECK(in_range(s, L));
    INFO("planner b4 " << r.value.cm.b4() << " margin " << s.margin << " (free " << rep.margin_free << "); grid b4 "
                       << g.e[0] << " margin " << g.margin << " (resolution " << g.res << ")");
    CHECK(std::fabs(s.margin - g.margin) <= g.res + 1e-6);
  }
}

TEST_CASE("joint ranges: bad ranges refused, given shapes checked", "[margin_ranges]") {
  LimitsD L;
  L.q_lo(1) = 1.0;
  L.q_hi(1) = 0.5;
  ffplan::PlanReport<double> rep;
  const auto r = front_door(kInQ1, kFinQ1, 4, L, &rep);
  REQUIRE_FALSE(r.ok());
  CHECK(r.code() == ffplan::ErrorCode::LimitsInvalid);
  CHECK(r.status.index == 1);
  // A given b4 that leaves the q1 range is refused, not replaced.
  const auto model = ffplan::make_model(Params::paper_example());
  auto rq = ffplan::PlanRequest<double>::with_b4(kInQ1, kFinQ1, 1.0, -21.0);
  rq.limits = q1_at_most(110);
  const auto g = ffplan::plan(model.value, rq, &rep);
  REQUIRE_FALSE(g.ok());
  CHECK(g.code() == ffplan::ErrorCode::JointRangeViolated);
  CHECK(rep.range_violation.joint == 0);
  CHECK(rep.range_violation.value > 110 * kDeg);
}

TEST_CASE("q2 range, degree 5 (the LP with the q2 band): in range, no worse than the quartic", "[margin_ranges]") {
  const Vec3 in = Vec3(0, -79.0, -45.7) * kDeg, fin = Vec3(-184.5, -34.5, 37.4) * kDeg;
  for (double q2_hi : {88.0, 86.0}) {
    CAPTURE(q2_hi);
    LimitsD L;
    L.q_hi(1) = q2_hi * kDeg;
    ffplan::PlanReport<double> r4, r5;
    const auto p4 = front_door(in, fin, 4, L, &r4);
    const auto p5 = front_door(in, fin, 5, L, &r5);
    REQUIRE(p4.ok());
    REQUIRE(p5.ok());
    CHECK(in_range(sample_plan(p5.value.cm), L));
    CHECK(r5.margin >= r4.margin - 1e-12);
  }
}

TEST_CASE("q1 range in float: the quartic choice agrees with double", "[margin_ranges]") {
  using Vf = ffplan::Vector3<float>;
  const Vf in = (kInQ1).cast<float>(), fin = (kFinQ1).cast<float>();
  ffplan::Limits<float> Lf;
  Lf.q_hi(0) = float(110 * kDeg);
  const auto f = ffplan::max_margin_b4(ffplan::SystemParams<float>::paper_example(), in, fin, Lf);
  REQUIRE(f.ok());
  const auto d = ffplan::max_margin_b4(Params::paper_example(), kInQ1, kFinQ1, q1_at_most(110));
  REQUIRE(d.ok());
  CHECK(std::fabs(f.value.margin - d.value.margin) < 1e-3);
  CHECK(f.value.range_joint == 0);
  // The float choice, planned in double, keeps the range (the float inset is 3.5e-5 rad).
  const double b = f.value.b4;
  CHECK(in_range(sample_shape(Params::paper_example(), kInQ1, kFinQ1, &b, 1), q1_at_most(110), 1e-5));
}
