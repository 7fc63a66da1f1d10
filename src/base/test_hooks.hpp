// Hooks the test suite uses to make rare moments likely; they do nothing in
// a normal run.
#pragma once

namespace vt {

// VIBROTRIAX_TEST_WRITE_DELAY_MS=N makes every write of results rows (each
// column of results.h5, each half of a journal record) sleep N ms first, so
// that a kill lands in the middle of one. No delay when unset.
void delay_write_for_tests();

}  // namespace vt
