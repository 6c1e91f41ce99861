// NumPy .npy files as images, in every build (no image library): what `np.save(path, a)`
// writes for a 2-D float array `a`. Format versions 1.0, 2.0 and 3.0 (they differ only in
// the header's length field and text encoding); dtype '<f4' or '<f8' (little-endian float32
// or float64); C order or Fortran order. Row 0 of the array (a[0, :]) is the image's row 0,
// the top of the picture (image.h: the +y edge of the receiver), as for every other format;
// column 0 is the left (-x). Values are taken as stored.
#pragma once

#include <cstdint>
#include <string>

#include "caustic/base/image.h"
#include "caustic/base/image_limits.h"

namespace caustic {

// The longest header read: 64 KiB. A 2-D float array's takes 118 bytes; NumPy itself reads
// headers of at most 10,000 bytes unless told otherwise.
inline constexpr std::size_t kMaxNpyHeaderBytes = std::size_t(1) << 16;

// What an .npy header says.
struct NpyHeader {
    int majorVersion = 0, minorVersion = 0;
    int rows = 0, cols = 0;        // the shape (rows, cols): height, width
    int bytesPerValue = 0;         // 4 ('<f4') or 8 ('<f8')
    bool fortranOrder = false;     // true: columns are contiguous (a[:, 0] first)
    std::uint64_t dataOffset = 0;  // where the values start: the preamble and the header
    std::uint64_t dataBytes() const { return std::uint64_t(rows) * cols * bytesPerValue; }
};

// True when `head` (a file's first bytes) starts with the .npy magic "\x93NUMPY".
bool isNpy(const std::string& head);

// The header of an .npy file from its first bytes (`head`, the whole file or at least
// kMaxNpyHeaderBytes + 12 of it) and the file's size in bytes. Checks, before any pixel
// memory exists: the magic, a version 1.0, 2.0 or 3.0, a header of at most kMaxNpyHeaderBytes
// that is a Python dict literal with exactly the keys 'descr', 'fortran_order' and 'shape',
// descr '<f4' or '<f8', a 2-D shape of 1 to 65536 a side and at most 2^26 values
// (image_limits.h),
// and a file of exactly dataOffset + dataBytes() bytes. Raises InputError(path, "", what was
// expected and what was found), one line.
NpyHeader parseNpyHeader(const std::string& head, std::uint64_t fileBytes, const std::string& path);

// The header of the regular file at `path` (parseNpyHeader's checks).
NpyHeader readNpyHeader(const std::string& path);

// The array in the file at `path` as an image of cols x rows pixels, values as stored
// (float32 widened exactly). Raises InputError(path, "", ...) for everything readNpyHeader
// refuses, a file that changed while it was read, and NaN or Inf values (naming the pixel).
// Negative values are returned as they are (the target loader refuses them).
Image readNpy(const std::string& path, NpyHeader* header = nullptr);

// Writes `img` as a version 1.0 '<f8' C-order .npy file of shape (height, width),
// atomically (file_util.h): np.load gives the image's pixels, row 0 first.
void writeNpy(const std::string& path, const Image& img);

}  // namespace caustic
