// Byte counts as users type and read them: "2G", "512M", "1.5GiB", "3000000" in, "12.3 MiB" out.
#pragma once
#include <cstdint>
#include <string>

namespace sdmvs {

// Parses a byte count: a non-negative number with an optional binary suffix K, M, G or T
// (powers of 1024; "KiB", "MB", "g" are read the same way). Throws Error("<what> '<text>':
// ...") when the text is not such a count or overflows 64 bits.
uint64_t ParseByteSize(const std::string& text, const std::string& what);

// "12.3 MiB" (one decimal, MiB below 10 GiB, GiB above).
std::string FormatBytes(uint64_t bytes);

}  // namespace sdmvs
