#include "accelid/evaluate/campaign.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <charconv>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "accelid/evaluate/monte_carlo.hpp"

namespace accelid {
namespace {

static_assert(std::endian::native == std::endian::little, "the binary run encoding is little-endian");

// ---- binary ----------------------------------------------------------------------------------------

class ByteWriter {
 public:
  template <typename T>
  void put(T value) {
    const auto* p = reinterpret_cast<const char*>(&value);
    bytes_.append(p, sizeof value);
  }
  void put_vector(const std::vector<double>& v) {
    put<std::uint64_t>(v.size());
    if (!v.empty()) bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof value);
    at_ += sizeof value;
    return value;
  }
  std::vector<double> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - at_) / sizeof(double)) fail();
    std::vector<double> v(static_cast<std::size_t>(n));
    if (!v.empty())
      std::memcpy(v.data(), bytes_.data() + at_, v.size() * sizeof(double));  // data() may be null
    at_ += v.size() * sizeof(double);
    return v;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - at_ < n) fail();
  }
  [[noreturn]] static void fail() { throw std::runtime_error("run result: truncated binary encoding"); }
  std::string_view bytes_;
  std::size_t at_ = 0;
};

void put_stats(ByteWriter& w, const ErrorStats& s) {
  w.put(s.count);
  w.put(s.missing);
  w.put(s.sum);
  w.put(s.sum_squares);
  w.put(s.max_abs);
}

ErrorStats get_stats(ByteReader& r) {
  ErrorStats s;
  s.count = r.get<std::int64_t>();
  s.missing = r.get<std::int64_t>();
  s.sum = r.get<double>();
  s.sum_squares = r.get<double>();
  s.max_abs = r.get<double>();
  return s;
}

// ---- text ------------------------------------------------------------------------------------------

void put_text(std::string& out, double value) {
  std::array<char, 40> buffer;
  const auto [end, ec] =
      std::to_chars(buffer.data(), buffer.data() + buffer.size(), value, std::chars_format::hex);
  out.push_back(' ');
  out.append(buffer.data(), end);
}

void put_text(std::string& out, std::int64_t value) {
  std::array<char, 24> buffer;
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.push_back(' ');
  out.append(buffer.data(), end);
}

void put_text(std::string& out, const ErrorStats& s) {
  put_text(out, s.count);
  put_text(out, s.missing);
  put_text(out, s.sum);
  put_text(out, s.sum_squares);
  put_text(out, s.max_abs);
}

void put_text(std::string& out, const std::vector<double>& v) {
  put_text(out, static_cast<std::int64_t>(v.size()));
  for (const double x : v) put_text(out, x);
}

class TextReader {
 public:
  explicit TextReader(std::string_view text) : text_(text) {}

  std::string_view token(const char* what) {
    while (at_ < text_.size() && text_[at_] == ' ') ++at_;
    const std::size_t begin = at_;
    while (at_ < text_.size() && text_[at_] != ' ') ++at_;
    if (begin == at_)
      throw std::runtime_error(std::string("missing ") + what + " (field " + std::to_string(field_ + 1) +
                               ")");
    ++field_;
    return text_.substr(begin, at_ - begin);
  }
  double number(const char* what) {
    const std::string_view t = token(what);
    double value = 0.0;
    // from_chars in hex mode does not accept "nan" everywhere: read the special values by name.
    if (t == "nan" || t == "-nan") return std::numeric_limits<double>::quiet_NaN();
    if (t == "inf") return std::numeric_limits<double>::infinity();
    if (t == "-inf") return -std::numeric_limits<double>::infinity();
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value, std::chars_format::hex);
    if (ec != std::errc{} || end != t.data() + t.size()) bad(what, t);
    return value;
  }
  std::int64_t integer(const char* what) {
    const std::string_view t = token(what);
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc{} || end != t.data() + t.size()) bad(what, t);
    return value;
  }
  ErrorStats stats() {
    ErrorStats s;
    s.count = integer("count");
    s.missing = integer("missing");
    s.sum = number("sum");
    s.sum_squares = number("sum of squares");
    s.max_abs = number("max |e|");
    return s;
  }
  std::vector<double> vector(const char* what) {
    const std::int64_t n = integer(what);
    if (n < 0 || static_cast<std::size_t>(n) > text_.size()) bad(what, std::to_string(n));
    std::vector<double> v(static_cast<std::size_t>(n));
    for (double& x : v) x = number(what);
    return v;
  }
  bool done() {
    while (at_ < text_.size() && text_[at_] == ' ') ++at_;
    return at_ == text_.size();
  }

 private:
  [[noreturn]] void bad(const char* what, std::string_view t) const {
    throw std::runtime_error(std::string(what) + " '" + std::string(t.substr(0, 40)) +
                             "' is not a number (field " + std::to_string(field_) + ")");
  }
  std::string_view text_;
  std::size_t at_ = 0;
  std::size_t field_ = 0;
};

}  // namespace

std::string encode_run_binary(const RunResult& run) {
  ByteWriter w;
  w.put<std::uint64_t>(run.methods.size());
  for (const MethodRunResult& m : run.methods) {
    for (const ErrorStats* s : {&m.alpha_p, &m.alpha_p_second_half, &m.alpha_c, &m.alpha_s, &m.omega0}) {
      put_stats(w, *s);
    }
    w.put(m.nis_sum);
    w.put(m.nis_count);
    w.put(m.step_ns);
    w.put_vector(m.alpha_p_error);
    w.put_vector(m.alpha_p_estimate);
    put_stats(w, m.z_ok);
    w.put(m.ok_beyond3);
    w.put(m.span_rows);
  }
  return w.take();
}

RunResult decode_run_binary(std::string_view bytes) {
  ByteReader r(bytes);
  RunResult run;
  const auto n = r.get<std::uint64_t>();
  if (n > bytes.size()) throw std::runtime_error("run result: bad method count in binary encoding");
  run.methods.resize(static_cast<std::size_t>(n));
  for (MethodRunResult& m : run.methods) {
    for (ErrorStats* s : {&m.alpha_p, &m.alpha_p_second_half, &m.alpha_c, &m.alpha_s, &m.omega0}) {
      *s = get_stats(r);
    }
    m.nis_sum = r.get<double>();
    m.nis_count = r.get<std::int64_t>();
    m.step_ns = r.get<double>();
    m.alpha_p_error = r.get_vector();
    m.alpha_p_estimate = r.get_vector();
    m.z_ok = get_stats(r);
    m.ok_beyond3 = r.get<std::int64_t>();
    m.span_rows = r.get<std::int64_t>();
  }
  if (!r.done()) throw std::runtime_error("run result: trailing bytes in binary encoding");
  return run;
}

std::string encode_run_text(const RunResult& run) {
  std::string out;
  std::size_t samples = 0;
  for (const MethodRunResult& m : run.methods) samples += m.alpha_p_error.size() + m.alpha_p_estimate.size();
  out.reserve(64 + 24 * samples);
  out += "methods";
  put_text(out, static_cast<std::int64_t>(run.methods.size()));
  for (const MethodRunResult& m : run.methods) {
    for (const ErrorStats* s : {&m.alpha_p, &m.alpha_p_second_half, &m.alpha_c, &m.alpha_s, &m.omega0}) {
      put_text(out, *s);
    }
    put_text(out, m.nis_sum);
    put_text(out, m.nis_count);
    put_text(out, m.step_ns);
    put_text(out, m.alpha_p_error);
    put_text(out, m.alpha_p_estimate);
    put_text(out, m.z_ok);
    put_text(out, m.ok_beyond3);
    put_text(out, m.span_rows);
  }
  return out;
}

RunResult decode_run_text(std::string_view text) {
  TextReader r(text);
  if (r.token("'methods'") != "methods") throw std::runtime_error("expected 'methods' (field 1)");
  const std::int64_t n = r.integer("method count");
  if (n < 0 || n > 64) throw std::runtime_error("method count " + std::to_string(n) + " out of range");
  RunResult run;
  run.methods.resize(static_cast<std::size_t>(n));
  for (MethodRunResult& m : run.methods) {
    for (ErrorStats* s : {&m.alpha_p, &m.alpha_p_second_half, &m.alpha_c, &m.alpha_s, &m.omega0})
      *s = r.stats();
    m.nis_sum = r.number("nis sum");
    m.nis_count = r.integer("nis count");
    m.step_ns = r.number("step ns");
    m.alpha_p_error = r.vector("alpha_p error");
    m.alpha_p_estimate = r.vector("alpha_p estimate");
    m.z_ok = r.stats();
    m.ok_beyond3 = r.integer("ok beyond 3 std");
    m.span_rows = r.integer("span rows");
  }
  if (!r.done()) throw std::runtime_error("unexpected text after the last method");
  return run;
}

void ThreadExecutor::execute(const std::vector<int>& todo, int threads, const RunCompute& compute,
                             const RunFinished& finished) {
  const int n = static_cast<int>(todo.size());
  std::mutex mutex;
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  const auto worker = [&] {
    try {
      for (int i = next++; i < n && !failed; i = next++) {
        RunResult result = compute(todo[static_cast<std::size_t>(i)]);
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failed) finished(todo[static_cast<std::size_t>(i)], std::move(result));
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  const int count = resolve_thread_count(threads, n);
  for (int i = 1; i < count; ++i) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace accelid
