// The three error channels (habit 6).
//  - Bad user input: InputError, carrying the file, the JSON pointer of the offending key and
//    what was expected. The CLI catches it once, prints one line and exits with code 2.
//  - Broken invariants: CAUSTIC_CHECK* macros, which print both operands and abort.
//  - CUDA calls: CUDA_CHECK in core/cuda (not here).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace caustic {

class InputError : public std::runtime_error {
  public:
    // file: the path as the user gave it (may be empty); pointer: an RFC 6901 JSON pointer
    // such as "/light/intensity" (may be empty for a whole file); expected: what would have
    // been accepted, optionally followed by what was found.
    InputError(std::string file, std::string pointer, std::string expected)
        : std::runtime_error(format(file, pointer, expected)),
          file_(std::move(file)),
          pointer_(std::move(pointer)),
          expected_(std::move(expected)) {}

    const std::string& file() const { return file_; }
    const std::string& pointer() const { return pointer_; }
    const std::string& expected() const { return expected_; }

  private:
    static std::string format(const std::string& file, const std::string& pointer,
                              const std::string& expected) {
        std::string s;
        if (!file.empty()) s += file + ": ";
        if (!pointer.empty()) s += pointer + ": ";
        return s + expected;
    }
    std::string file_, pointer_, expected_;
};

namespace detail {
template <typename A, typename B>
[[noreturn]] void checkFailed(const char* file, int line, const char* expr, const A& a,
                              const B& b) {
    std::ostringstream os;
    os << file << ":" << line << ": check failed: " << expr << " (" << a << " vs " << b << ")";
    std::fprintf(stderr, "%s\n", os.str().c_str());
    std::abort();
}
[[noreturn]] inline void checkFailed(const char* file, int line, const char* expr) {
    std::fprintf(stderr, "%s:%d: check failed: %s\n", file, line, expr);
    std::abort();
}
}  // namespace detail

}  // namespace caustic

#define CAUSTIC_CHECK(x) ((x) ? (void)0 : ::caustic::detail::checkFailed(__FILE__, __LINE__, #x))
#define CAUSTIC_CHECK_OP(a, b, op)                                                            \
    do {                                                                                      \
        const auto& caustic_a_ = (a);                                                         \
        const auto& caustic_b_ = (b);                                                         \
        if (!(caustic_a_ op caustic_b_))                                                      \
            ::caustic::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b, caustic_a_, \
                                           caustic_b_);                                       \
    } while (0)
#define CAUSTIC_CHECK_EQ(a, b) CAUSTIC_CHECK_OP(a, b, ==)
#define CAUSTIC_CHECK_NE(a, b) CAUSTIC_CHECK_OP(a, b, !=)
#define CAUSTIC_CHECK_LT(a, b) CAUSTIC_CHECK_OP(a, b, <)
#define CAUSTIC_CHECK_LE(a, b) CAUSTIC_CHECK_OP(a, b, <=)
#define CAUSTIC_CHECK_GT(a, b) CAUSTIC_CHECK_OP(a, b, >)
#define CAUSTIC_CHECK_GE(a, b) CAUSTIC_CHECK_OP(a, b, >=)
