#pragma once
// A second core for ops too small for an OpenMP fork/join. A batch-1 denoiser
// forward runs in a SerialRegion (core/parallel.h): its ~100 ops take a few µs
// each, and a parallel region costs ~3 µs plus a barrier, so splitting them over
// OpenMP threads gains nothing. run_pair() instead hands one half of an op to a
// single helper thread that spins between tasks (a hand-off costs well under
// 1 µs), and never waits for a half the helper has not started: when the caller
// has finished its own half and the helper has not claimed the other yet (busy,
// descheduled, or asleep), the caller runs that half too. A loaded machine then
// costs the split, not a stall.
//
// The helper starts on first use, spins for ~0.2 ms after each task and then
// sleeps until the next one. One thread at a time uses it: a call from a second
// thread while the first one's task is out runs both halves itself.
// pair_available() says whether a split is worth asking for on this thread.
#include <cstdint>

namespace caslayout {

// True when run_pair may split work on this thread: more than one thread was
// configured (set_num_threads), the thread is inside a SerialRegion, not inside
// an OpenMP region, not the helper itself, and the helper is not disabled
// (CASLAYOUT_PAIR=0 in the environment, or set_pair_enabled(false)).
bool pair_available();

// Turns the split on or off for the whole process (CASLAYOUT_PAIR=0 starts it
// off); off, pair_available() is false everywhere.
void set_pair_enabled(bool on);
bool pair_enabled();

// Tests: while paused, the helper claims no half (the caller runs both);
// pair_helper_halves() counts the halves the helper has run.
void pause_pair_helper_for_testing(bool paused);
uint64_t pair_helper_halves();

// Calls half(ctx, 0) on this thread and half(ctx, 1) on the helper or, when the
// helper has not claimed it by then, on this thread after half 0. Returns when
// both have run. The halves must not throw.
void run_pair(void (*half)(void* ctx, int which), void* ctx);

// The same with a callable taking the half's index.
template <typename F>
void run_pair(F& f) {
  run_pair([](void* c, int which) { (*static_cast<F*>(c))(which); }, &f);
}

}  // namespace caslayout
