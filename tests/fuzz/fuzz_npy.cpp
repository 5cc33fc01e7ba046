// libFuzzer target: .npy parsing from memory (ParseNpy). Any input must either parse or raise
// rfb::InputError; whatever parses must serialise and parse back to the same array.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "methods/motion/npy.h"
#include "sim/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rfb::motion;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  NpyArray array;
  try {
    array = ParseNpy(bytes, "fuzz.npy");
  } catch (const rfb::InputError&) {
    return 0;
  }
  const NpyArray again = ParseNpy(SerializeNpy(array), "reserialised.npy");
  const bool same = again.dtype == array.dtype && again.shape == array.shape && again.ints == array.ints &&
                    again.strings == array.strings && again.floats.size() == array.floats.size() &&
                    (array.floats.empty() ||
                     std::memcmp(again.floats.data(), array.floats.data(), array.floats.size() * sizeof(double)) == 0);
  if (!same) std::abort();
  if (array.dtype == NpyDType::kUnicode) {  // text has no matrix form: an InputError, nothing else
    try {
      MatrixFromNpy(array);
    } catch (const rfb::InputError&) {
      return 0;
    }
    std::abort();
  }
  if (array.NumElements() <= (1 << 20)) {
    const RowMatrixXd matrix = MatrixFromNpy(array);
    if (matrix.size() != array.NumElements()) std::abort();
  }
  return 0;
}
