// A thin, pointer-tracking view on nlohmann::json for validating user files: every accessor
// raises InputError with the file, the JSON pointer and what was expected.
#pragma once

#include <cmath>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/base/vec.h"

namespace caustic::detail {

class JsonView {
  public:
    JsonView(const nlohmann::json& j, std::string file, std::string pointer = "")
        : j_(&j), file_(std::move(file)), pointer_(std::move(pointer)) {}

    const nlohmann::json& json() const { return *j_; }
    const std::string& pointer() const { return pointer_; }
    const std::string& file() const { return file_; }

    [[noreturn]] void fail(const std::string& expected) const {
        throw InputError(file_, pointer_.empty() ? "/" : pointer_, expected);
    }

    bool has(const std::string& key) const { return j_->is_object() && j_->contains(key); }

    // The member `key`; raises "missing required key (expected <what>)" when absent.
    JsonView at(const std::string& key, const std::string& what = "") const {
        requireObject();
        auto it = j_->find(key);
        if (it == j_->end())
            throw InputError(
                file_, pointer_ + "/" + escape(key),
                "missing required key" + (what.empty() ? "" : " (expected " + what + ")"));
        return JsonView(*it, file_, pointer_ + "/" + escape(key));
    }
    JsonView at(std::size_t i) const {
        return JsonView((*j_)[i], file_, pointer_ + "/" + std::to_string(i));
    }

    void requireObject() const {
        if (!j_->is_object()) fail("expected an object, got " + describe());
    }

    // Fails on any key not in `allowed`.
    void onlyKeys(std::initializer_list<const char*> allowed) const {
        onlyKeys(std::vector<std::string>(allowed.begin(), allowed.end()));
    }
    void onlyKeys(const std::vector<std::string>& allowed) const {
        requireObject();
        for (auto it = j_->begin(); it != j_->end(); ++it) {
            bool ok = false;
            for (const std::string& a : allowed) ok = ok || it.key() == a;
            if (!ok) {
                std::string list;
                for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
                throw InputError(file_, pointer_ + "/" + escape(it.key()),
                                 "unknown key (expected one of: " + list + ")");
            }
        }
    }

    double number(double lo = -std::numeric_limits<double>::infinity(),
                  double hi = std::numeric_limits<double>::infinity(),
                  const char* what = "a finite number") const {
        if (!j_->is_number()) fail(std::string("expected ") + what + ", got " + describe());
        const double v = j_->get<double>();
        if (!std::isfinite(v) || v < lo || v > hi)
            fail(std::string("expected ") + what + ", got " + describe());
        return v;
    }
    double positive(const char* what = "a finite number > 0") const {
        const double v = number(-std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::infinity(), what);
        if (!(v > 0)) fail(std::string("expected ") + what + ", got " + describe());
        return v;
    }
    long long integer(long long lo, long long hi) const {
        const std::string what =
            "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
        if (!j_->is_number_integer()) {
            // Accept 4.0 but not 4.5.
            if (j_->is_number_float()) {
                const double d = j_->get<double>();
                if (std::isfinite(d) && d == std::floor(d) && d >= double(lo) && d <= double(hi))
                    return static_cast<long long>(d);
            }
            fail("expected " + what + ", got " + describe());
        }
        long long v;
        if (j_->is_number_unsigned()) {
            const auto u = j_->get<unsigned long long>();
            if (u > static_cast<unsigned long long>(std::numeric_limits<long long>::max()))
                fail("expected " + what + ", got " + describe());
            v = static_cast<long long>(u);
        } else {
            v = j_->get<long long>();
        }
        if (v < lo || v > hi) fail("expected " + what + ", got " + describe());
        return v;
    }
    std::string string() const {
        if (!j_->is_string()) fail("expected a string, got " + describe());
        return j_->get<std::string>();
    }
    std::string oneOf(std::initializer_list<const char*> values) const {
        std::string list;
        for (const char* a : values) list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
        if (!j_->is_string()) fail("expected one of " + list + ", got " + describe());
        const std::string s = j_->get<std::string>();
        for (const char* a : values)
            if (s == a) return s;
        fail("expected one of " + list + ", got " + describe());
    }
    bool boolean() const {
        if (!j_->is_boolean()) fail("expected true or false, got " + describe());
        return j_->get<bool>();
    }
    // An array of exactly n finite numbers.
    std::vector<double> numbers(std::size_t n) const {
        if (!j_->is_array() || j_->size() != n)
            fail("expected an array of " + std::to_string(n) + " numbers, got " + describe());
        std::vector<double> v(n);
        for (std::size_t i = 0; i < n; ++i) v[i] = at(i).number();
        return v;
    }
    Vec3d vec3() const {
        const auto v = numbers(3);
        return {v[0], v[1], v[2]};
    }
    // [lo, hi] with lo < hi.
    std::pair<double, double> range() const {
        const auto v = numbers(2);
        if (!(v[0] < v[1])) fail("expected [min, max] with min < max, got " + describe());
        return {v[0], v[1]};
    }

    std::string describe() const {
        std::string s = j_->dump();
        if (s.size() > 40) s = s.substr(0, 37) + "...";
        return s;
    }

    static std::string escape(const std::string& key) {
        std::string out;
        for (char c : key) {
            if (c == '~')
                out += "~0";
            else if (c == '/')
                out += "~1";
            else
                out += c;
        }
        return out;
    }

  private:
    const nlohmann::json* j_;
    std::string file_;
    std::string pointer_;
};

}  // namespace caustic::detail
