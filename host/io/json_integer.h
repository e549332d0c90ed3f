// Reading a JSON number as an integer type without undefined behaviour: nlohmann's get<int>()
// of 1e99 or of -5.5 into size_t is a float-to-integer conversion out of range (UB), and of an
// integer too wide for the type silently wraps. Readers of our files use this and refuse the
// value, naming the key, when it is empty. Header-only; the includer brings nlohmann/json.hpp.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>

namespace goniocal::io {

// The value as T when it is a JSON integer (not a float, not a string) within T's range.
template <typename T, typename Json>
std::optional<T> json_integer(const Json& value) {
  bool fits = false;
  if (value.is_number_unsigned()) {
    fits = value.template get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<T>::max());
  } else if (value.is_number_integer()) {
    const std::int64_t x = value.template get<std::int64_t>();
    fits = x >= std::int64_t(std::numeric_limits<T>::min()) &&
           (x < 0 || std::uint64_t(x) <= std::uint64_t(std::numeric_limits<T>::max()));
  }
  if (!fits) return std::nullopt;
  return value.template get<T>();
}

}  // namespace goniocal::io
