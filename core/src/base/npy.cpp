#include "caustic/base/npy.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"

namespace caustic {

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicBytes = 6;
const std::string kWhat = "a NumPy .npy file";
constexpr long long kSaturated = 1000000000000000000;  // 10^18: larger integers are this

// A Python literal as far as an .npy header uses one: strings, True/False/None, integers,
// tuples, lists and dicts (the last three only to say what was found).
struct Literal {
    enum class Kind { String, Bool, None, Int, Tuple, List, Dict } kind = Kind::None;
    std::string text;            // String
    bool flag = false;           // Bool
    long long number = 0;        // Int (saturated at +-kSaturated)
    std::vector<Literal> items;  // Tuple, List; Dict: key, value, key, value, ...
};

// The header text's literal, by recursive descent; throws the reason (with the byte offset)
// as a std::string.
class LiteralParser {
  public:
    explicit LiteralParser(const std::string& s) : s_(s) {}

    Literal parseAll() {
        Literal v = value(0);
        skipSpace();
        if (i_ != s_.size()) fail("text after the literal");
        return v;
    }

  private:
    [[noreturn]] void fail(const std::string& what) const {
        throw "a Python dict literal, as np.save writes it; got " + what + " at byte " +
            std::to_string(i_) + " of the header";
    }
    void skipSpace() {
        while (i_ < s_.size() &&
               (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r'))
            ++i_;
    }
    bool word(const char* w) {
        const std::size_t n = std::strlen(w);
        if (s_.compare(i_, n, w) != 0) return false;
        i_ += n;
        return true;
    }
    Literal value(int depth) {
        if (depth > 8) fail("nesting deeper than 8 levels");
        skipSpace();
        if (i_ >= s_.size()) fail("the end of the header where a value was due");
        Literal v;
        const char c = s_[i_];
        if (c == '\'' || c == '"') {
            v.kind = Literal::Kind::String;
            ++i_;
            while (true) {
                if (i_ >= s_.size()) fail("a string without its closing quote");
                if (s_[i_] == c) break;
                if (s_[i_] == '\\' && i_ + 1 < s_.size()) ++i_;
                v.text += s_[i_++];
            }
            ++i_;
        } else if (c == '(' || c == '[' || c == '{') {
            const char close = c == '(' ? ')' : c == '[' ? ']' : '}';
            v.kind = c == '('   ? Literal::Kind::Tuple
                     : c == '[' ? Literal::Kind::List
                                : Literal::Kind::Dict;
            ++i_;
            bool oneWithoutComma = false;  // (3) is 3 in Python, not a tuple
            while (true) {
                skipSpace();
                if (i_ < s_.size() && s_[i_] == close) break;
                v.items.push_back(value(depth + 1));
                skipSpace();
                if (v.kind == Literal::Kind::Dict) {
                    if (i_ >= s_.size() || s_[i_] != ':') fail("a dict entry without ':'");
                    ++i_;
                    v.items.push_back(value(depth + 1));
                    skipSpace();
                }
                if (i_ < s_.size() && s_[i_] == ',') {
                    ++i_;
                    continue;
                }
                if (i_ < s_.size() && s_[i_] == close) {
                    oneWithoutComma = v.items.size() == 1;
                    break;
                }
                fail(std::string("no ',' or '") + close + "' after an item");
            }
            ++i_;
            if (v.kind == Literal::Kind::Tuple && oneWithoutComma) return v.items[0];
        } else if (c == '-' || (c >= '0' && c <= '9')) {
            v.kind = Literal::Kind::Int;
            const bool negative = c == '-';
            if (negative) ++i_;
            if (i_ >= s_.size() || s_[i_] < '0' || s_[i_] > '9') fail("'-' without digits");
            while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') {
                const long long digit = s_[i_] - '0';
                v.number = v.number >= kSaturated / 10 ? kSaturated : v.number * 10 + digit;
                ++i_;
            }
            if (i_ < s_.size() && (s_[i_] == 'L' || s_[i_] == 'l')) ++i_;  // Python 2's long
            if (negative) v.number = -v.number;
        } else if (word("True")) {
            v.kind = Literal::Kind::Bool;
            v.flag = true;
        } else if (word("False")) {
            v.kind = Literal::Kind::Bool;
        } else if (word("None")) {
            v.kind = Literal::Kind::None;
        } else {
            fail("something that is not a literal");
        }
        return v;
    }

    const std::string& s_;
    std::size_t i_ = 0;
};

// Text from the file shown in a message: printable ASCII only, at most 24 characters.
std::string shown(const std::string& s) {
    std::string r;
    for (char c : s.substr(0, 24)) r += (c >= 32 && c < 127) ? c : '?';
    return s.size() > 24 ? r + "..." : r;
}

const char* kindName(Literal::Kind k) {
    switch (k) {
        case Literal::Kind::String:
            return "a string";
        case Literal::Kind::Bool:
            return "True or False";
        case Literal::Kind::None:
            return "None";
        case Literal::Kind::Int:
            return "an integer";
        case Literal::Kind::Tuple:
            return "a tuple";
        case Literal::Kind::List:
            return "a list";
        case Literal::Kind::Dict:
            return "a dict";
    }
    return "?";
}

// Why descr is not one we read, for the message.
std::string descrProblem(const std::string& d) {
    if (d.size() >= 2 && d[0] == '>') return "big-endian";
    const char type = d.size() >= 2 && (d[0] == '<' || d[0] == '|' || d[0] == '=') ? d[1] : d[0];
    switch (type) {
        case 'i':
        case 'u':
            return "integers";
        case 'b':
        case '?':
            return "booleans";
        case 'c':
            return "complex numbers";
        case 'O':
            return "Python objects";
        case 'f':
            return "a float of another size";
        case 'U':
        case 'S':
        case 'a':
            return "strings";
        case 'M':
        case 'm':
            return "dates or times";
        default:
            return "not a float";
    }
}

std::uint64_t littleEndian(const std::string& s, std::size_t at, int bytes) {
    std::uint64_t v = 0;
    for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
    return v;
}

}  // namespace

bool isNpy(const std::string& head) {
    return head.size() >= kMagicBytes && head.compare(0, kMagicBytes, kMagic, kMagicBytes) == 0;
}

NpyHeader parseNpyHeader(const std::string& head, std::uint64_t fileBytes,
                         const std::string& path) {
    auto refuse = [&](const std::string& what) {
        return InputError(path, "", "cannot read the NumPy array: expected " + what);
    };
    if (!isNpy(head))
        throw refuse("a file starting with the .npy magic \\x93NUMPY, got other bytes");
    if (head.size() < 8) throw refuse("a format version after the magic, got the end of the file");
    NpyHeader h;
    h.majorVersion = static_cast<unsigned char>(head[6]);
    h.minorVersion = static_cast<unsigned char>(head[7]);
    if (h.majorVersion < 1 || h.majorVersion > 3 || h.minorVersion != 0)
        throw refuse("format version 1.0, 2.0 or 3.0, got " + std::to_string(h.majorVersion) + "." +
                     std::to_string(h.minorVersion));
    // 1.0: a 2-byte header length; 2.0 and 3.0: 4 bytes (3.0 allows UTF-8 in the header,
    // which a dtype we read never has).
    const std::size_t lengthBytes = h.majorVersion == 1 ? 2 : 4;
    const std::size_t start = 8 + lengthBytes;
    if (head.size() < start)
        throw refuse("the header's length after the version, got the end of the file");
    const std::uint64_t headerBytes = littleEndian(head, 8, int(lengthBytes));
    if (headerBytes > kMaxNpyHeaderBytes)
        throw refuse("a header of at most " + std::to_string(kMaxNpyHeaderBytes) +
                     " bytes, got one of " + std::to_string(headerBytes));
    if (head.size() < start + headerBytes)
        throw refuse("a header of the " + std::to_string(headerBytes) +
                     " bytes its length says, got a file that ends inside it (truncated)");
    h.dataOffset = start + headerBytes;
    const std::string text = head.substr(start, headerBytes);

    Literal dict;
    try {
        dict = LiteralParser(text).parseAll();
    } catch (const std::string& why) {
        throw refuse("a header that is " + why);
    }
    if (dict.kind != Literal::Kind::Dict)
        throw refuse("a header that is a Python dict literal, got " +
                     std::string(kindName(dict.kind)));
    const Literal *descr = nullptr, *fortran = nullptr, *shape = nullptr;
    for (std::size_t k = 0; k + 1 < dict.items.size(); k += 2) {
        const Literal& key = dict.items[k];
        const Literal* value = &dict.items[k + 1];
        const std::string name = key.kind == Literal::Kind::String ? key.text : "";
        const Literal** slot = name == "descr"           ? &descr
                               : name == "fortran_order" ? &fortran
                               : name == "shape"         ? &shape
                                                         : nullptr;
        if (!slot)
            throw refuse("a header with the keys 'descr', 'fortran_order' and 'shape' only, got " +
                         (key.kind == Literal::Kind::String ? "'" + shown(name) + "'"
                                                            : std::string(kindName(key.kind))));
        if (*slot) throw refuse("a header with each key once, got '" + name + "' twice");
        *slot = value;
    }
    for (auto [p, name] : {std::pair{descr, "descr"}, std::pair{fortran, "fortran_order"},
                           std::pair{shape, "shape"}})
        if (!p)
            throw refuse(
                "a header with the keys 'descr', 'fortran_order' and 'shape', got none "
                "named '" +
                std::string(name) + "'");

    if (descr->kind != Literal::Kind::String)
        throw refuse("dtype '<f4' or '<f8' (little-endian float32 or float64), got " +
                     std::string(descr->kind == Literal::Kind::List ? "a structured dtype"
                                                                    : kindName(descr->kind)));
    if (descr->text == "<f4")
        h.bytesPerValue = 4;
    else if (descr->text == "<f8")
        h.bytesPerValue = 8;
    else
        throw refuse("dtype '<f4' or '<f8' (little-endian float32 or float64), got '" +
                     shown(descr->text) + "' (" + descrProblem(descr->text) +
                     "; a.astype('<f4') converts)");
    if (fortran->kind != Literal::Kind::Bool)
        throw refuse("'fortran_order' True or False, got " + std::string(kindName(fortran->kind)));
    h.fortranOrder = fortran->flag;

    if (shape->kind != Literal::Kind::Tuple)
        throw refuse("'shape' a tuple (rows, columns), got " + std::string(kindName(shape->kind)));
    for (const Literal& n : shape->items)
        if (n.kind != Literal::Kind::Int || n.number < 0)
            throw refuse("'shape' a tuple of non-negative integers");
    if (shape->items.size() != 2) {
        std::string dims;
        for (const Literal& n : shape->items)
            dims += (dims.empty() ? "" : ", ") + std::to_string(n.number);
        if (shape->items.size() == 1) dims += ",";
        throw refuse("a 2-D array (rows, columns), got shape (" + dims + ")");
    }
    const long long rows = shape->items[0].number, cols = shape->items[1].number;
    if (rows == 0 || cols == 0)
        throw refuse("an array with pixels, got shape (" + std::to_string(rows) + ", " +
                     std::to_string(cols) + ")");
    if (rows > kMaxImageSidePx || cols > kMaxImageSidePx || rows * cols > kMaxImagePixels)
        throw InputError(path, "",
                         "expected an image of at most " + std::to_string(kMaxImageSidePx) +
                             " pixels a side and " + std::to_string(kMaxImagePixels) +
                             " pixels in all, got " + std::to_string(cols) + " x " +
                             std::to_string(rows) + " (shape (" + std::to_string(rows) + ", " +
                             std::to_string(cols) + "))");
    h.rows = int(rows);
    h.cols = int(cols);
    const std::uint64_t want = h.dataOffset + h.dataBytes();
    if (fileBytes != want)
        throw refuse(std::to_string(h.dataBytes()) + " bytes of values after the header (shape (" +
                     std::to_string(rows) + ", " + std::to_string(cols) + "), " +
                     std::to_string(h.bytesPerValue) + " bytes each), got " +
                     (fileBytes < h.dataOffset ? std::string("none")
                                               : std::to_string(fileBytes - h.dataOffset)) +
                     (fileBytes < want ? " (truncated)" : ""));
    return h;
}

NpyHeader readNpyHeader(const std::string& path) {
    const std::string head = readFileHead(path, 12 + kMaxNpyHeaderBytes, kWhat);
    std::error_code ec;
    const std::uint64_t bytes = std::filesystem::file_size(path, ec);
    return parseNpyHeader(head, ec ? 0 : bytes, path);
}

Image readNpy(const std::string& path, NpyHeader* headerOut) {
    // The header read first bounds what is read: its size and one byte more, so that a file
    // that grew since is seen. The whole file is then checked again as it was read.
    const NpyHeader first = readNpyHeader(path);
    const std::uint64_t total = first.dataOffset + first.dataBytes();
    const std::string bytes = readFileHead(path, std::size_t(total + 1), kWhat);
    const NpyHeader h = parseNpyHeader(bytes, bytes.size(), path);
    Image img(h.cols, h.rows);
    const char* data = bytes.data() + h.dataOffset;
    for (int r = 0; r < h.rows; ++r)
        for (int c = 0; c < h.cols; ++c) {
            // C order: a[r, c] at r * cols + c; Fortran order: at c * rows + r.
            const std::size_t k =
                h.fortranOrder ? std::size_t(c) * h.rows + r : std::size_t(r) * h.cols + c;
            std::uint64_t u = 0;
            for (int b = h.bytesPerValue - 1; b >= 0; --b)
                u = (u << 8) | static_cast<unsigned char>(data[k * h.bytesPerValue + b]);
            const double v = h.bytesPerValue == 4
                                 ? double(std::bit_cast<float>(static_cast<std::uint32_t>(u)))
                                 : std::bit_cast<double>(u);
            if (!std::isfinite(v))
                throw InputError(path, "",
                                 "expected finite pixel values, found NaN or Inf at pixel (" +
                                     std::to_string(c) + ", " + std::to_string(r) + ")");
            img.at(c, r) = v;
        }
    if (headerOut) *headerOut = h;
    return img;
}

void writeNpy(const std::string& path, const Image& img) {
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (" +
                         std::to_string(img.height) + ", " + std::to_string(img.width) + "), }";
    // As NumPy pads it: spaces and a newline to a multiple of 64 bytes with the 10-byte
    // preamble, so that the values are aligned.
    const std::size_t padded = (10 + header.size() + 1 + 63) / 64 * 64 - 10;
    header.append(padded - header.size() - 1, ' ');
    header += '\n';
    std::string out(kMagic, kMagicBytes);
    out += '\x01';
    out += '\x00';
    out += static_cast<char>(header.size() & 0xff);
    out += static_cast<char>(header.size() >> 8);
    out += header;
    out.reserve(out.size() + img.pixels.size() * 8);
    for (double v : img.pixels) {
        const std::uint64_t u = std::bit_cast<std::uint64_t>(v);
        for (int b = 0; b < 8; ++b) out += static_cast<char>((u >> (8 * b)) & 0xff);
    }
    writeFileAtomic(path, out);
}

}  // namespace caustic
