/* Callgrind client requests for dmpbench's instruction counter (dmpbench/bench/client.py).
 *
 * Each function is one client request of valgrind's callgrind.h.  Outside valgrind a
 * client request is a short no-op instruction sequence, so these calls are harmless in a
 * native process.
 */
#include <valgrind/callgrind.h>

int dmpbench_running_on_valgrind(void) { return RUNNING_ON_VALGRIND; }
void dmpbench_start_instrumentation(void) { CALLGRIND_START_INSTRUMENTATION; }
void dmpbench_stop_instrumentation(void) { CALLGRIND_STOP_INSTRUMENTATION; }
void dmpbench_zero_stats(void) { CALLGRIND_ZERO_STATS; }
void dmpbench_toggle_collect(void) { CALLGRIND_TOGGLE_COLLECT; }
void dmpbench_dump_stats_at(const char *label) { CALLGRIND_DUMP_STATS_AT(label); }
