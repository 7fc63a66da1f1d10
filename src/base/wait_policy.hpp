// How the threads of a parallel region wait for each other (at a barrier,
// and between regions): libgomp spins for GOMP_SPINCOUNT iterations, then
// sleeps on a futex. Its default when the user set nothing is 300,000
// iterations (about 3 ms), which costs nothing on an idle machine and ten
// times the run's time beside a busy process: a thread that spins while
// its partner is descheduled keeps the partner from the core for a whole
// time slice, at every barrier. vibrotriax bounds the spin instead
// (perf/busy_machine.sh measures the choice), unless the user said
// otherwise with OMP_WAIT_POLICY or GOMP_SPINCOUNT: theirs win.
#pragma once

#include <string>

namespace vt {

// The spin count vibrotriax sets when the user set none. (Under valgrind
// the re-execution runs natively, valgrind not following it: a profiling
// script sets GOMP_SPINCOUNT itself.)
inline constexpr long kSpinCount = 1000;

// libgomp reads its variables once, as it loads, before main: so when
// neither is set, this sets GOMP_SPINCOUNT (and VIBROTRIAX_WAIT_POLICY, to
// say it was ours) and executes this binary again, with the same
// arguments. Returns when nothing needed doing, or the exec failed (then
// libgomp's default stays). Call first thing in main.
void settle_wait_policy(char** argv);

// What the threads do while waiting, and who said so, for the banner:
// "spin 1000 then sleep (vibrotriax's default)", "OMP_WAIT_POLICY=passive
// (the environment)".
std::string wait_policy_description();

}  // namespace vt
