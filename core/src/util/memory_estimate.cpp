#include <meshmatch/util/memory_estimate.h>

#include <algorithm>
#include <limits>

namespace meshmatch {

namespace {

// Saturating: absurd counts give SIZE_MAX (certainly refused), never a wrapped small value.
std::size_t clamp_bytes(long double b) {
  const long double max = static_cast<long double>(std::numeric_limits<std::size_t>::max());
  return b >= max ? std::numeric_limits<std::size_t>::max() : static_cast<std::size_t>(std::max<long double>(b, 0));
}

constexpr long double kMB = 1024.0L * 1024.0L;

}  // namespace

std::size_t estimate_match_bytes(long long source_vertices, long long target_vertices, int max_vertices) {
  auto one = [&](long long n) {
    const long double matched = max_vertices > 0 ? std::min<long double>(n, max_vertices) : n;
    return 10240.0L * matched + 1024.0L * n;
  };
  return clamp_bytes(one(source_vertices) + one(target_vertices) + 32 * kMB);
}

std::size_t estimate_spectrum_bytes(long long vertices, int k) {
  const long double n = vertices;
  return clamp_bytes(n * 8.0L * (3.0L * k + 1) + 2048.0L * n + 8 * kMB);
}

std::size_t estimate_fields_bytes(long long vertices, int count) {
  const long double n = vertices;
  return clamp_bytes(n * 8.0L * count + 3072.0L * n + 8 * kMB);
}

std::size_t estimate_load_bytes(std::size_t file_bytes) {
  return clamp_bytes(4.0L * static_cast<long double>(file_bytes) + kMB);
}

}  // namespace meshmatch
