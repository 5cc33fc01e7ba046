// What the training commands (rfb evaluator train, rfb generator train-vae) share: the progress
// line with an ETA, and Ctrl-C/SIGTERM turned into the trainer's stop flag (it saves its state at
// the next batch and the same command resumes).
#pragma once

#include <atomic>
#include <csignal>
#include <cstdio>
#include <functional>
#include <string>

namespace rfb::cli {

// "<label>: epoch e/E batch b/B loss L  S s, ETA T s" on stderr. The ETA uses the rate since this
// run's first report, so that a resumed run estimates well.
inline std::function<void(int, int, int, int, double, double)> TrainingProgress(std::string label) {
  return [label = std::move(label), first_done = -1.0, first_seconds = 0.0](int epoch, int epochs, int batch, int batches, double loss,
                                                                           double seconds) mutable {
    const double done = (epoch - 1) + static_cast<double>(batch) / batches;
    if (first_done < 0) first_done = done, first_seconds = seconds;
    const double rate = seconds > first_seconds ? (done - first_done) / (seconds - first_seconds) : 0.0;  // epochs/s
    std::fprintf(stderr, "%s: epoch %d/%d batch %d/%d loss %.5f  %.1f s, ETA %.0f s\n", label.c_str(), epoch, epochs, batch, batches,
                 loss, seconds, rate > 0 ? (epochs - done) / rate : 0.0);
  };
}

// While alive, SIGINT and SIGTERM set stop() instead of ending the process.
class StopOnSignal {
 public:
  StopOnSignal() {
    Flag().store(false);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  std::atomic<bool>* stop() { return &Flag(); }

 private:
  static std::atomic<bool>& Flag() {
    static std::atomic<bool> flag{false};
    return flag;
  }
  static void OnSignal(int) { Flag().store(true); }
};

}  // namespace rfb::cli
