#include "caustic/base/json_file.h"

#include <string_view>
#include <unordered_set>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"

namespace caustic {

namespace {

using Json = nlohmann::json;

// A first pass over the text that builds nothing: it stops at the first level too deep or
// the first repeated key, so that the parse proper (the second pass) only ever sees text
// that is safe to turn into values.
class Screen final : public nlohmann::json_sax<Json> {
  public:
    std::string error, pointer;

    bool null() override { return value(); }
    bool boolean(bool) override { return value(); }
    bool number_integer(number_integer_t) override { return value(); }
    bool number_unsigned(number_unsigned_t) override { return value(); }
    bool number_float(number_float_t, const string_t&) override { return value(); }
    bool string(string_t&) override { return value(); }
    bool binary(binary_t&) override { return value(); }

    bool start_object(std::size_t) override { return open(true); }
    bool end_object() override { return close(); }
    bool start_array(std::size_t) override { return open(false); }
    bool end_array() override { return close(); }

    bool key(string_t& k) override {
        Level& top = levels_.back();
        top.key = k;
        if (!top.keys.insert(k).second) {
            pointer = path();
            error = "duplicate key (each key may appear once in an object)";
            return false;
        }
        return true;
    }

    bool parse_error(std::size_t, const std::string&,
                     const nlohmann::detail::exception& e) override {
        std::string what = e.what();
        const auto at = what.find("] ");  // drop "[json.exception.parse_error.101] "
        if (at != std::string::npos) what = what.substr(at + 2);
        pointer.clear();
        error = "invalid JSON (" + what + ")";
        return false;
    }

  private:
    struct Level {
        bool object = false;
        std::size_t index = 0;  // arrays: the element being read
        std::string key;        // objects: the member being read
        std::unordered_set<std::string> keys;
    };

    bool open(bool object) {
        if (levels_.size() >= std::size_t(kMaxJsonDepth)) {
            pointer.clear();  // 64 levels of "/0/0/...": too long to help
            error = "expected JSON nested at most " + std::to_string(kMaxJsonDepth) +
                    " levels deep, got deeper";
            return false;
        }
        Level l;
        l.object = object;
        levels_.push_back(std::move(l));
        return true;
    }
    bool close() {
        levels_.pop_back();
        return value();
    }
    // A value (or a whole object or array) is complete: the enclosing array moves on.
    bool value() {
        if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
        return true;
    }
    // The JSON pointer of the value being read (RFC 6901).
    std::string path() const {
        std::string p;
        for (const Level& l : levels_) {
            p += '/';
            if (!l.object) {
                p += std::to_string(l.index);
                continue;
            }
            for (char c : l.key)
                p += c == '~' ? std::string("~0") : c == '/' ? "~1" : std::string(1, c);
        }
        return p;
    }

    std::vector<Level> levels_;
};

}  // namespace

Json parseJsonText(const std::string& text, const std::string& file) {
    // The library reads a NUL byte as the end of the text: "{...}\0garbage" would pass.
    if (const auto nul = text.find('\0'); nul != std::string::npos)
        throw InputError(file, "",
                         "invalid JSON (a NUL byte at offset " + std::to_string(nul) +
                             ": binary data, not JSON text)");
    Screen screen;
    if (!Json::sax_parse(text, &screen)) throw InputError(file, screen.pointer, screen.error);
    try {
        return Json::parse(text);
    } catch (const Json::exception& e) {  // the screen passed it: not expected, but say so
        throw InputError(file, "", std::string("invalid JSON (") + e.what() + ")");
    }
}

Json readJsonFile(const std::string& path) {
    return parseJsonText(readRegularFile(path, kMaxJsonBytes, "a JSON file"), path);
}

}  // namespace caustic
