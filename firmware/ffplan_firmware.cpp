// Bare-metal demonstration of the ffplan core (issue 14): plans the paper's Section IV example (Table 1, T = 10 s,
// (10, 40, 45) deg to (-45, 60, 70) deg, b4 = 1), evaluates it at t = 0, 2.5, 5, 7.5, 10 s and computes the exact
// reachable interval of theta_0_fin (reachable_attitudes, b4 in the paper's [-100, 100]), and, under joint limits
// (|tau| <= 1 N m, |q_dot| <= 0.5 rad/s), the shortest quintic duration and the time-optimal (TOPP-RA) duration.
//
// One source, two builds:
//  - ARM (Cortex-M4F, freestanding, no printf, no heap): output by ARM semihosting SYS_WRITE0, exit by SYS_EXIT;
//    the scalar type is FFPLAN_FW_SCALAR (float or double). startup_mps2.c and mps2_an386.ld make the image.
//  - host (g++, double): the reference, the same lines on stdout.
//  - FFPLAN_FW_FRONT_DOOR=1 (double only): the same plan made through the front door (make_model, plan(Model,
//    PlanRequest)), to measure what the front door costs in code and stack.
// Each number is printed as "key 0x<raw IEEE bits> <decimal>", the bits being exact (compare.py reads them), the
// decimal (9 significant digits, written by hand) for people.
#include <cstdint>
#include <cstring>

#include <ffplan/ffplan.hpp>

#ifndef FFPLAN_FW_SCALAR
#define FFPLAN_FW_SCALAR double
#endif
using Scalar = FFPLAN_FW_SCALAR;

// ---------------------------------------------------------------------------------------------------------------
// Output and exit.
#if defined(__arm__)
namespace {
constexpr int kSysWrite0 = 0x04;
constexpr int kSysExit = 0x18;
constexpr int kAdpStoppedApplicationExit = 0x20026;  // angel_SWIReason_ReportException reasons
constexpr int kAdpStoppedRunTimeErrorUnknown = 0x20023;

int semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
}  // namespace
extern "C" void fw_put(const char* s) { semihost(kSysWrite0, s); }
extern "C" [[noreturn]] void fw_exit(int ok) {
  semihost(kSysExit, reinterpret_cast<const void*>(ok ? kAdpStoppedApplicationExit : kAdpStoppedRunTimeErrorUnknown));
  for (;;) {
  }
}
// Replaces newlib's abort() (which would pull in signal handling): a failed core invariant ends the run.
extern "C" [[noreturn]] void abort(void) {
  fw_put("abort\n");
  fw_exit(0);
}
extern "C" unsigned fw_stack_used();  // startup_mps2.c: high-water mark of the painted stack
#else
#include <cstdio>
#include <cstdlib>
extern "C" void fw_put(const char* s) { std::fputs(s, stdout); }
extern "C" [[noreturn]] void fw_exit(int ok) { std::exit(ok ? 0 : 1); }
#endif

namespace {

// A line of text in a fixed buffer (no heap, no printf).
struct Line {
  char buf[160];
  int n = 0;
  void ch(char c) {
    if (n < int(sizeof(buf)) - 2) buf[n++] = c;
  }
  void str(const char* s) {
    while (*s) ch(*s++);
  }
  void uint(unsigned long long v) {
    char d[24];
    int k = 0;
    do {
      d[k++] = char('0' + v % 10);
      v /= 10;
    } while (v);
    while (k) ch(d[--k]);
  }
  void hex(unsigned long long v, int digits) {
    str("0x");
    for (int i = digits - 1; i >= 0; --i) ch("0123456789abcdef"[(v >> (4 * i)) & 0xF]);
  }
  // Decimal with 9 significant digits, d.dddddddde[+-]xx (for reading only; the bits are the record).
  void dec(double x) {
    if (x != x) return str("nan");
    if (x < 0) {
      ch('-');
      x = -x;
    }
    if (x > 1.7e308) return str("inf");
    if (x == 0) return str("0");
    int e = 0;
    while (x >= 10) { x /= 10; ++e; }
    while (x < 1) { x *= 10; --e; }
    unsigned long long m = static_cast<unsigned long long>(x * 1e8 + 0.5);  // 9 digits
    if (m >= 1000000000ULL) { m /= 10; ++e; }
    char d[9];
    for (int i = 8; i >= 0; --i) { d[i] = char('0' + m % 10); m /= 10; }
    ch(d[0]);
    ch('.');
    for (int i = 1; i < 9; ++i) ch(d[i]);
    ch('e');
    ch(e < 0 ? '-' : '+');
    if (e < 0) e = -e;
    if (e < 10) ch('0');
    uint(static_cast<unsigned>(e));
  }
  void end() {
    buf[n++] = '\n';
    buf[n] = '\0';
    fw_put(buf);
    n = 0;
  }
};

void put_value(const char* key, Scalar v) {
  Line l;
  l.str(key);
  l.ch(' ');
  if (sizeof(Scalar) == 8) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    l.hex(bits, 16);
  } else {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    l.hex(bits, 8);
  }
  l.ch(' ');
  l.dec(static_cast<double>(v));
  l.end();
}

void put_text(const char* a, const char* b = "") {
  Line l;
  l.str(a);
  l.str(b);
  l.end();
}

// key = prefix + name, e.g. "t=2.5 theta0".
void put_at(const char* prefix, const char* name, Scalar v) {
  char key[64];
  int n = 0;
  for (const char* p = prefix; *p && n < 40; ++p) key[n++] = *p;
  key[n++] = ' ';
  for (const char* p = name; *p && n < 62; ++p) key[n++] = *p;
  key[n] = '\0';
  put_value(key, v);
}

}  // namespace

int main() {
  using namespace ffplan;
  const Scalar deg = pi<Scalar>() / Scalar(180);
  const SystemParams<Scalar> p = SystemParams<Scalar>::paper_example();
  const Vector3<Scalar> start(Scalar(10) * deg, Scalar(40) * deg, Scalar(45) * deg);
  const Vector3<Scalar> goal(Scalar(-45) * deg, Scalar(60) * deg, Scalar(70) * deg);
  put_text("ffplan firmware, scalar = ", sizeof(Scalar) == 8 ? "double" : "float");

#if FFPLAN_FW_FRONT_DOOR
  // The front door: a validated model and a request (double only: it can fall back to the general-mount planners).
  const Result<Model<Scalar>> model = make_model(p);
  if (!model) fw_exit(0);
  static Result<AnyPlan<Scalar>> r;  // about 8 kB (a Plan and a GeneralPlan): static, not on the stack
  r = plan(model.value, PlanRequest<Scalar>::with_b4(start, goal, Scalar(10), Scalar(1)));
  put_text("plan (front door): ", r.message());
  if (!r || !r.value.is_cm) fw_exit(0);
  const Plan<Scalar>& pl = r.value.cm;
#else
  const Result<Plan<Scalar>> r = plan(p, start, goal, Scalar(10), Scalar(1));
  put_text("plan: ", r.message());
  if (!r) fw_exit(0);
  const Plan<Scalar>& pl = r.value;
#endif
  put_value("alpha0", pl.alpha.alpha0);
  put_value("alpha1", pl.alpha.alpha1);
  put_value("alpha2", pl.alpha.alpha2);
  put_value("alpha3", pl.alpha.alpha3);
  const char* bname[5] = {"b0", "b1", "b2", "b3", "b4"};
  for (int i = 0; i < 5; ++i) put_value(bname[i], pl.b.c[i]);
  put_value("h_min", pl.h_range.min);
  put_value("h_max", pl.h_range.max);
  put_value("margin", pl.margin());

  const Scalar times[5] = {Scalar(0), Scalar(2.5), Scalar(5), Scalar(7.5), Scalar(10)};
  const char* tname[5] = {"t=0", "t=2.5", "t=5", "t=7.5", "t=10"};
  for (int i = 0; i < 5; ++i) {
    const Result<PlanState<Scalar>> s = evaluate(pl, times[i]);
    if (!s) {
      put_text("evaluate: ", s.message());
      fw_exit(0);
    }
    const PlanState<Scalar>& st = s.value;
    put_at(tname[i], "theta0", st.theta(0));
    put_at(tname[i], "theta1", st.theta(1));
    put_at(tname[i], "theta2", st.theta(2));
    put_at(tname[i], "theta0_dot", st.theta_dot(0));
    put_at(tname[i], "q1_dot", st.q_dot(0));
    put_at(tname[i], "q2_dot", st.q_dot(1));
    put_at(tname[i], "h", st.h);
    put_at(tname[i], "tau1", st.tau(0));
    put_at(tname[i], "tau2", st.tau(1));
  }

  const Result<Reachability<Scalar>> re = reachable_attitudes(p, start, goal(1), goal(2));
  put_text("reachable_attitudes: ", re.message());
  if (!re || re.value.empty) fw_exit(0);
  put_value("reach_lo", re.value.lo);
  put_value("reach_hi", re.value.hi);
  put_value("reach_lo_b4", re.value.at_lo.b4);
  put_value("reach_hi_b4", re.value.at_hi.b4);
  put_value("bound_lo", re.value.bound_lo);
  put_value("bound_hi", re.value.bound_hi);

  // Joint limits (|tau_j| <= 1 N m, |q_dot_j| <= 0.5 rad/s): the shortest quintic timing of this path
  // (minimum_duration) and the time-optimal law (TOPP-RA on 1001 knots; its workspace and law are static).
  Limits<Scalar> lim;
  lim.tau_max << Scalar(1), Scalar(1);
  lim.q_dot_max << Scalar(0.5), Scalar(0.5);
  const auto md = minimum_duration(pl, lim);
  put_text("minimum_duration: ", md.message());
  if (!md) fw_exit(0);
  put_value("min_T", md.value.T);
  put_value("min_T_bound", Scalar(2 * int(md.value.active.kind) + md.value.active.joint));
  static ToppWorkspace<Scalar> ws;
  static RetimedPlan<Plan<Scalar>> rp;
  const Status st = retime_time_optimal(pl, lim, ws, rp);
  put_text("retime_time_optimal: ", st.message);
  if (!st) fw_exit(0);
  put_value("topt_T", rp.T);
  put_value("topt_T_bound", Scalar(2 * int(rp.law.limiting.kind) + rp.law.limiting.joint));
#if defined(__arm__)
  {
    Line l;
    l.str("stack_used_bytes ");
    l.uint(fw_stack_used());
    l.end();
  }
#endif
  put_text("done");
  fw_exit(1);
}
