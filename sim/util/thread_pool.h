// A fixed set of worker threads for data-parallel loops (e.g. stepping N independent worlds).
// ParallelFor(n, fn) calls fn(i) for every i in [0, n) exactly once and returns when all are
// done; which thread runs which i is not fixed, so fn(i) must touch only item i's data. With
// one thread (or n == 1) everything runs on the calling thread. An exception thrown by fn is
// rethrown on the calling thread (the first one, by item index) after the loop has finished.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rfb {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);  // threads >= 1, counting the calling thread
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  void ParallelFor(int n, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  void RunItems();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* job_ = nullptr;
  int items_ = 0, next_ = 0, busy_ = 0;
  long long generation_ = 0;
  bool quit_ = false;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace rfb
