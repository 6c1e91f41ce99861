// The largest image read, in any format (image_io.h, npy.h): 65536 pixels a side and 2^26
// pixels (8192 x 8192) in all, the largest receiver. A header that claims more is refused
// before any pixel memory exists.
#pragma once

namespace caustic {

inline constexpr int kMaxImageSidePx = 65536;
inline constexpr long long kMaxImagePixels = 1ll << 26;

}  // namespace caustic
