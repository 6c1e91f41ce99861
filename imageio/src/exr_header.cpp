#include "caustic/exr_header.h"

#include <cstring>

namespace caustic {

namespace {

// An attribute name from the file, fit for a one-line message.
std::string printable(const std::string& name) {
    std::string s;
    for (char c : name.substr(0, 40)) s += (c >= 0x20 && c < 0x7f) ? c : '?';
    return name.size() > 40 ? s + "..." : s;
}

}  // namespace

std::string exrHeaderProblem(const std::string& head, std::uint64_t fileBytes) {
    // Magic (4 bytes), version and flags (4 bytes): bit 12 of the flags marks a multi-part
    // file (a sequence of headers ended by an empty one), bit 10 long attribute names.
    if (head.size() < 8) return "a file shorter than its version field";
    const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(head[i]); };
    const std::uint32_t flags =
        byte(4) | byte(5) << 8 | byte(6) << 16 | std::uint32_t(byte(7)) << 24;
    const bool multipart = (flags & 0x1000u) != 0;
    const std::size_t maxName = (flags & 0x400u) ? 255 : 31;
    std::size_t at = 8;
    // A NUL-terminated string of at most maxName characters at `at`; false if there is none.
    auto text = [&](std::string* out) {
        const std::size_t end = head.find('\0', at);
        if (end == std::string::npos || end - at > maxName) return false;
        *out = head.substr(at, end - at);
        at = end + 1;
        return true;
    };
    for (int part = 0;; ++part) {
        if (multipart && part > 0) {
            if (at >= head.size()) return "a multi-part header list that does not end";
            if (head[at] == '\0') return "";  // the empty header: the end of the list
        }
        for (;;) {
            std::string raw, type;
            if (!text(&raw)) return "an attribute name that does not end";
            if (raw.empty()) break;  // the end of this header
            const std::string name = printable(raw);
            if (!text(&type)) return "attribute " + name + ": a type name that does not end";
            if (at + 4 > head.size()) return "attribute " + name + ": no size";
            std::int32_t size;
            std::memcpy(&size, head.data() + at, 4);  // little-endian, as the machine
            at += 4;
            if (size < 0 ||
                std::uint64_t(size) > fileBytes - std::min<std::uint64_t>(at, fileBytes))
                return "attribute " + name + " claims " + std::to_string(size) +
                       " bytes, more than the file holds";
            if (at + std::size_t(size) > head.size())
                return "attribute " + name + " reaches past the first " +
                       std::to_string(head.size()) + " bytes (a header too long to read)";
            at += std::size_t(size);
        }
        if (!multipart) return "";
        if (part > 1000) return "more than 1000 parts";
    }
}

}  // namespace caustic
