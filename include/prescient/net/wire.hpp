// net/wire.hpp: the little-endian byte order of prescient's link packets (readers and writers over spans).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

// hand-written: C++20 has std::endian but no std::byteswap (C++23), and these shift loops compile to single moves
namespace prescient::net::wire {

// every integer and double of a link packet is little-endian, written byte by byte (independent of the host)
inline void put_u64(std::span<std::uint8_t> out, std::size_t at, std::uint64_t v) {
  for (std::size_t k = 0; k < 8; ++k) out[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}
inline void put_u32(std::span<std::uint8_t> out, std::size_t at, std::uint32_t v) {
  for (std::size_t k = 0; k < 4; ++k) out[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}
inline void put_u16(std::span<std::uint8_t> out, std::size_t at, std::uint16_t v) {
  out[at] = static_cast<std::uint8_t>(v);
  out[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_i64(std::span<std::uint8_t> out, std::size_t at, std::int64_t v) {
  put_u64(out, at, static_cast<std::uint64_t>(v));
}
inline void put_f64(std::span<std::uint8_t> out, std::size_t at, double v) {
  put_u64(out, at, std::bit_cast<std::uint64_t>(v));
}

inline std::uint64_t get_u64(std::span<const std::uint8_t> in, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t k = 0; k < 8; ++k) v |= static_cast<std::uint64_t>(in[at + k]) << (8 * k);
  return v;
}
inline std::uint32_t get_u32(std::span<const std::uint8_t> in, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(in[at + k]) << (8 * k);
  return v;
}
inline std::uint16_t get_u16(std::span<const std::uint8_t> in, std::size_t at) {
  return static_cast<std::uint16_t>(in[at] | (in[at + 1] << 8));
}
inline std::int64_t get_i64(std::span<const std::uint8_t> in, std::size_t at) {
  return static_cast<std::int64_t>(get_u64(in, at));
}
inline double get_f64(std::span<const std::uint8_t> in, std::size_t at) {
  return std::bit_cast<double>(get_u64(in, at));
}

// a 4-character magic as the u32 its bytes read as ("PCMD" -> 'P' first on the wire)
constexpr std::uint32_t magic(const char (&text)[5]) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(text[0])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(text[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(text[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(text[3])) << 24;
}

}  // namespace prescient::net::wire
