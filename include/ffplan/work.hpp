// ffplan: the work hook. Every capped loop of the core calls FFPLAN_WORK_HOOK() once per iteration (a Newton
// step, a line-search trial, a bisection or root-finding step, a quadrature panel, a sample). By default it
// expands to nothing, so the core's build is unchanged; a test build may define it before including any ffplan
// header (for example to count iterations: tests/fuzz/fuzz_core.cpp checks that no call exceeds a fixed
// budget). The hook must not throw, allocate or call back into ffplan. docs/flight.md lists the loops and caps.
#pragma once

#ifndef FFPLAN_WORK_HOOK
/// Called once per iteration of a capped loop; a no-op unless defined before the first ffplan header.
#define FFPLAN_WORK_HOOK() static_cast<void>(0)
#endif
