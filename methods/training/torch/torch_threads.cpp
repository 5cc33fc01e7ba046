#include "methods/training/torch/torch_threads.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include <algorithm>

namespace rfb::training {
namespace {

// OpenBLAS's own entry points, looked up at run time: another BLAS does not have them.
template <typename Fn>
Fn OpenBlasFunction(const char* name) {
  return reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, name));
}

}  // namespace

void SetTorchThreads(int threads) {
  at::set_num_threads(std::max(1, threads));
  if (auto set_blas_threads = OpenBlasFunction<void (*)(int)>("openblas_set_num_threads")) set_blas_threads(1);
}

bool BlasAllowsConcurrentCalls() {
  // openblas_get_parallel: 0 = the serial build, 1 = pthreads, 2 = OpenMP.
  auto parallel = OpenBlasFunction<int (*)()>("openblas_get_parallel");
  return parallel == nullptr || parallel() != 0;
}

}  // namespace rfb::training
