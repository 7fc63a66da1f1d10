// SIGINT and SIGTERM ask a run to stop cleanly: the handler only records the
// signal; the run loop finishes its step, writes a checkpoint and exits.
#pragma once

namespace vt {

void install_stop_handlers();
// The signal received (SIGINT, SIGTERM), or 0.
int stop_signal();
// For tests: forget a received signal.
void clear_stop_signal();

}  // namespace vt
