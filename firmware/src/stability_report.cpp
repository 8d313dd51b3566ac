// stability::format: the certificate's figures as text, into a caller's buffer. No printf (newlib's may allocate
// for floating point), no heap: a four-significant-digit formatter of its own.
#include <cmath>

#include "firmware/stability/stability.hpp"

namespace firmware::stability {
namespace {

class Writer {
 public:
  Writer(char* buf, std::size_t size) noexcept : buf_(buf), size_(size) {}

  Writer& put(const char* s) noexcept {
    for (; *s != '\0'; ++s) put_char(*s);
    return *this;
  }
  Writer& integer(long v) noexcept {
    char d[24];
    int n = 0;
    const bool neg = v < 0;
    unsigned long u = neg ? 0UL - static_cast<unsigned long>(v) : static_cast<unsigned long>(v);
    do {
      d[n++] = static_cast<char>('0' + static_cast<int>(u % 10UL));
      u /= 10UL;
    } while (u != 0UL && n < 24);
    if (neg) put_char('-');
    while (n > 0) put_char(d[--n]);
    return *this;
  }
  // Four significant digits, trailing zeros dropped; plain for 1e-4 <= |x| < 1e6, else d.ddde+X.
  Writer& num(double x) noexcept {
    if (std::isnan(x)) return put("nan");
    if (x < 0.0) put_char('-');
    const double a = std::fabs(x);
    if (std::isinf(a)) return put("inf");
    if (a == 0.0) return put("0");
    int e = static_cast<int>(std::floor(std::log10(a)));
    // The mantissa a / 10^e; below 1e-300 in two steps, since 10^e itself underflows to 0 for subnormal a.
    const double mantissa = e < -300 ? a * 1e300 / std::pow(10.0, static_cast<double>(e + 300))
                                     : a / std::pow(10.0, static_cast<double>(e));
    long digits = std::lround(mantissa * 1000.0);
    if (digits >= 10000) digits = std::lround(static_cast<double>(digits) / 10.0), ++e;
    if (digits < 1000) digits *= 10, --e;  // log10 rounded up
    char d[4];
    for (int i = 3; i >= 0; --i) d[i] = static_cast<char>('0' + digits % 10), digits /= 10;
    int last = 3;  // last digit worth printing
    while (last > 0 && d[last] == '0') --last;
    if (e >= -4 && e < 6) {
      if (e < 0) {
        put("0.");
        for (int i = -1; i > e; --i) put_char('0');
        for (int i = 0; i <= last; ++i) put_char(d[i]);
        return *this;
      }
      for (int i = 0; i <= e || i <= last; ++i) {
        if (i == e + 1) put_char('.');
        put_char(i < 4 ? d[i] : '0');
      }
      return *this;
    }
    put_char(d[0]);
    if (last > 0) put_char('.');
    for (int i = 1; i <= last; ++i) put_char(d[i]);
    put_char('e');
    if (e > 0) put_char('+');
    return integer(e);
  }
  std::size_t finish() noexcept {
    if (size_ > 0) buf_[len_ < size_ ? len_ : size_ - 1] = '\0';
    return len_;
  }

 private:
  void put_char(char c) noexcept {
    if (len_ + 1 < size_) buf_[len_] = c;
    ++len_;
  }
  char* buf_;
  std::size_t size_;
  std::size_t len_ = 0;
};

const char* verdict_name(axis::ParamError e) noexcept {
  switch (e) {
    case axis::ParamError::ok: return "passes";
    case axis::ParamError::eq7_violated: return "REFUSED (eq7_violated)";
    case axis::ParamError::sampled_unstable: return "REFUSED (sampled_unstable)";
    case axis::ParamError::sector_too_small: return "REFUSED (sector_too_small)";
    default: return "REFUSED";
  }
}

}  // namespace

std::size_t format(const StabilityReport& r, char* buf, std::size_t size) noexcept {
  Writer w(buf, size);
  const LoopModel& m = r.model;
  w.put("continuous loop: Eq. (7) (J*Kp - B*Kd)/(Kt*Kd^2) = ").num(r.eq7);
  w.put(r.eq7 <= 1.0 ? " <= 1 holds" : " > 1 VIOLATED").put("; inf over w of 1 + Re(1/G(jw)) = ").num(r.margin_inf);
  w.put(" (w -> inf)\n");
  w.put("sampled loop: ").num(m.control_rate_hz).put(" Hz, velocity ");
  if (m.observer) {
    w.put("observer alpha = ").num(m.observer_alpha).put(", beta = ").num(m.observer_beta);
  } else if (m.measured_velocity) {
    w.put("from the drive");
  } else {
    w.put("backward difference over N = ").integer(m.velocity_window).put(" ticks");
  }
  w.put(", delay d = ").integer(m.delay_ticks).put(" ticks\n");
  if (!r.sampled_stable) {
    w.put("  UNSTABLE at k = 1\n");
  } else {
    w.put("  stable at k = 1, unstable from k = ").num(r.k_limit);
    if (r.k_limit_hz > 0.0) w.put(" (Nyquist crossing at ").num(r.k_limit_hz).put(" Hz)");
    w.put("\n  discrete circle criterion certifies the sector [1, ").num(r.k2).put("]");
    if (r.k2_hz > 0.0) w.put(" (binding at ").num(r.k2_hz).put(" Hz)");
    w.put("; required k2 >= ").num(r.min_k2).put("\n");
  }
  w.put("certificate: ").put(verdict_name(r.verdict));
  if (r.verdict != axis::ParamError::ok) w.put(": ").put(axis::to_string(r.verdict));
  w.put("\n");
  return w.finish();
}

}  // namespace firmware::stability
