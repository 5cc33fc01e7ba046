// How many threads a torch computation uses, set in one place for every torch user (trainers,
// evaluator, generator, policies). Including this header does not bring in libtorch.
//
// libtorch's matrix products go through the system BLAS (Debian: OpenBLAS, .ci/install-deps.sh).
// Its threaded build is used with one BLAS thread: torch's intra-op count alone decides how work
// is split (the same results as the serial build), and no BLAS threads spin beside the
// simulator's. Its serial build is not safe to call from two threads at once (its buffers are
// shared; two threads sampling side by side on it gave wrong numbers), which
// BlasAllowsConcurrentCalls reports.
#pragma once

namespace rfb::training {

// torch's intra-op threads (at least 1), and an OpenBLAS build with its own threads pinned to one.
void SetTorchThreads(int threads);

// False when the loaded BLAS is OpenBLAS's serial build (unsafe from several threads at once);
// true for its threaded builds and for other BLAS libraries.
bool BlasAllowsConcurrentCalls();

}  // namespace rfb::training
