// VT_PLAIN_LOOPS: a function whose loops GCC must not vectorise (GCC's
// attribute; clang does not know it, and need not). The reasons are at each
// use.
#pragma once

#if defined(__GNUC__) && !defined(__clang__)
#define VT_PLAIN_LOOPS __attribute__((optimize("no-tree-vectorize")))
#else
#define VT_PLAIN_LOOPS
#endif
