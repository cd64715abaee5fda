// The helper thread of core/pair_thread.h.
//
// One task slot, published by a sequence number. The caller writes the task,
// then `posted` = seq; whoever moves `claimed` from seq − 1 to seq (one CAS)
// runs half 1: the helper as soon as it sees the post, or the caller once its
// own half is done. `done` = seq says the helper finished a half it claimed.
// `owner` keeps a second calling thread out: it runs both halves itself.
#include "core/pair_thread.h"

#include <omp.h>

#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include "core/parallel.h"

namespace caslayout {

namespace {

// Spin iterations (each one cpu_relax(), ~10-40 ns on current x86 cores) the helper
// waits for the next task before it goes to sleep: the gaps between the GEMMs
// of one forward are a few µs, the gap between two scenes far longer.
constexpr int kSpinRounds = 20000;
// Spins of a caller waiting for a half the helper claimed before it yields the
// core (the helper may have been descheduled on a loaded machine).
constexpr int kWaitSpins = 4000;

struct Slot {
  std::atomic<uint64_t> posted{0}, claimed{0}, done{0};
  void (*half)(void*, int) = nullptr;
  void* ctx = nullptr;
  std::atomic<bool> owner{false};        // a caller is between post and return
  std::atomic<bool> enabled{true};       // set_pair_enabled / CASLAYOUT_PAIR
  std::atomic<bool> helper_paused{false};  // tests: the helper claims nothing
  std::atomic<uint64_t> helper_halves{0};
  // Sleep/wake of an idle helper.
  std::atomic<bool> sleeping{false};
  std::mutex m;
  std::condition_variable cv;
};

bool disabled_by_env() {
  const char* e = std::getenv("CASLAYOUT_PAIR");
  return e && std::strcmp(e, "0") == 0;
}

// Never destroyed: the detached helper may still wait on it while static
// destructors run at exit (exit() then ends the thread wherever it is; it never
// holds a task at that point, since a caller waits for the half it claimed).
Slot& slot() {
  static Slot* s = [] {
    auto* p = new Slot;
    p->enabled.store(!disabled_by_env());
    return p;
  }();
  return *s;
}

thread_local bool t_is_helper = false;

// The spin-wait hint (PAUSE on x86: frees the core's shared resources, cuts power).
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

// Spins, then sleeps, until a task newer than `seen` is posted; returns its number.
uint64_t wait_for_post(Slot& s, uint64_t seen) {
  for (int i = 0; i < kSpinRounds; ++i) {
    const uint64_t p = s.posted.load(std::memory_order_acquire);
    if (p != seen) return p;
    cpu_relax();
  }
  std::unique_lock<std::mutex> lock(s.m);
  s.sleeping.store(true);  // seq_cst: pairs with the caller's post-then-check in wake_helper
  uint64_t p;
  while ((p = s.posted.load()) == seen) s.cv.wait(lock);
  s.sleeping.store(false);
  return p;
}

void helper_loop() {
  t_is_helper = true;
  Slot& s = slot();
  uint64_t seen = 0;
  for (;;) {
    const uint64_t seq = wait_for_post(s, seen);
    seen = seq;
    if (s.helper_paused.load(std::memory_order_relaxed)) continue;
    uint64_t expect = seq - 1;
    if (!s.claimed.compare_exchange_strong(expect, seq)) continue;  // the caller took it
    s.half(s.ctx, 1);
    s.helper_halves.fetch_add(1, std::memory_order_relaxed);
    s.done.store(seq, std::memory_order_release);
  }
}

void start_helper_once() {
  static std::once_flag once;
  std::call_once(once, [] { std::thread(helper_loop).detach(); });
}

void wake_helper(Slot& s) {
  if (!s.sleeping.load()) return;
  std::lock_guard<std::mutex> lock(s.m);
  s.cv.notify_one();
}

}  // namespace

bool pair_available() {
  return in_serial_region() && configured_threads() > 1 && !t_is_helper && !omp_in_parallel() &&
         slot().enabled.load(std::memory_order_relaxed);
}

void set_pair_enabled(bool on) { slot().enabled.store(on); }
bool pair_enabled() { return slot().enabled.load(); }
void pause_pair_helper_for_testing(bool paused) { slot().helper_paused.store(paused); }
uint64_t pair_helper_halves() { return slot().helper_halves.load(); }

void run_pair(void (*half)(void*, int), void* ctx) {
  Slot& s = slot();
  if (t_is_helper || s.owner.exchange(true, std::memory_order_acquire)) {
    // Another thread is using the helper (or this is the helper): no split.
    half(ctx, 0);
    half(ctx, 1);
    return;
  }
  start_helper_once();
  const uint64_t seq = s.posted.load(std::memory_order_relaxed) + 1;
  s.half = half;
  s.ctx = ctx;
  s.posted.store(seq);  // seq_cst: publishes half/ctx, and orders before the sleeping check
  wake_helper(s);
  half(ctx, 0);
  uint64_t expect = seq - 1;
  if (s.claimed.compare_exchange_strong(expect, seq)) {
    half(ctx, 1);  // the helper had not started it
  } else {
    for (int i = 0; s.done.load(std::memory_order_acquire) != seq; ++i) {
      if (i < kWaitSpins) cpu_relax();
      else std::this_thread::yield();
    }
  }
  s.owner.store(false, std::memory_order_release);
}

}  // namespace caslayout
