#include <meshmatch/util/parallel.h>

#include <condition_variable>
#include <mutex>
#include <system_error>

namespace meshmatch {

// The workers wait for a new generation; worker k takes part in it if k < wanted.
struct ParallelWorkers::State {
  std::mutex busy;  // held by the caller whose loop the workers run
  std::mutex mu;
  std::condition_variable start, done;
  std::vector<std::thread> threads;
  void (*task)(void*) = nullptr;
  void* context = nullptr;
  std::uint64_t generation = 0;
  int wanted = 0, running = 0;
  bool stop = false;

  void loop(int k) {
    std::uint64_t seen = 0;
    for (;;) {
      void (*t)(void*) = nullptr;
      void* c = nullptr;
      {
        std::unique_lock<std::mutex> l(mu);
        start.wait(l, [&] { return stop || (generation != seen && k < wanted); });
        if (stop) return;
        seen = generation;
        t = task;
        c = context;
      }
      t(c);
      std::lock_guard<std::mutex> l(mu);
      if (--running == 0) done.notify_all();
    }
  }
};

ParallelWorkers& ParallelWorkers::instance() {
  static ParallelWorkers w;
  return w;
}

ParallelWorkers::~ParallelWorkers() {
  if (!state_) return;
  {
    std::lock_guard<std::mutex> l(state_->mu);
    state_->stop = true;
  }
  state_->start.notify_all();
  for (auto& t : state_->threads) t.join();
  delete state_;
}

bool ParallelWorkers::run(int extra, void (*task)(void*), void* context) {
  static std::mutex init;
  {
    std::lock_guard<std::mutex> l(init);
    if (!state_) state_ = new State;
  }
  State& s = *state_;
  std::unique_lock<std::mutex> busy(s.busy, std::try_to_lock);
  if (!busy.owns_lock()) return false;
  while (static_cast<int>(s.threads.size()) < extra) {
    try {
      const int k = static_cast<int>(s.threads.size());
      s.threads.emplace_back([&s, k] { s.loop(k); });
    } catch (const std::system_error&) {
      break;
    }
  }
  extra = std::min(extra, static_cast<int>(s.threads.size()));
  if (extra <= 0) return false;
  {
    std::lock_guard<std::mutex> l(s.mu);
    s.task = task;
    s.context = context;
    s.wanted = extra;
    s.running = extra;
    ++s.generation;
  }
  s.start.notify_all();
  task(context);
  std::unique_lock<std::mutex> l(s.mu);
  s.done.wait(l, [&] { return s.running == 0; });
  return true;
}

}  // namespace meshmatch
