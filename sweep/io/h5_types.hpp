// Helpers of the HDF5 wrappers' source files (h5.cpp, h5_data.cpp): the HDF5 types of the
// element types, integers of any stored size, string types and fixed-length strings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include <hdf5.h>

#include "sweep/io/h5.hpp"

namespace vibroshear::h5::detail {

template <Element T> hid_t memory_type() {
    if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
    else if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
    else if constexpr (std::is_same_v<T, std::uint64_t>) return H5T_NATIVE_UINT64;
    else if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
    else if constexpr (std::is_same_v<T, std::int8_t>) return H5T_NATIVE_INT8;
    else return H5T_NATIVE_UINT8;
}

// Stored little-endian whatever the machine, so files are the same everywhere.
template <Element T> hid_t file_type() {
    if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
    else if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
    else if constexpr (std::is_same_v<T, std::uint64_t>) return H5T_STD_U64LE;
    else if constexpr (std::is_same_v<T, std::int32_t>) return H5T_STD_I32LE;
    else if constexpr (std::is_same_v<T, std::int8_t>) return H5T_STD_I8LE;
    else return H5T_STD_U8LE;
}

// An integer of `size` bytes and signedness `sign`, to and from int64.
void store_integer(void* out, std::size_t size, H5T_sign_t sign, std::int64_t value);
std::int64_t load_integer(const void* in, std::size_t size, H5T_sign_t sign);

// A copy of `type` fit for reading strings into memory.
Datatype string_memory_type(hid_t type, const std::string& where);

// Fixed-length strings: each element up to its first NUL.
std::vector<std::string> split_fixed(const std::vector<char>& buffer, std::size_t width, std::size_t n);

}  // namespace vibroshear::h5::detail
