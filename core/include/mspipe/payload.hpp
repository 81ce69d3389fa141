// Payloads and packets: how typed data travels between stages.
//
// A payload type is any C++ type given a stable name with MSPIPE_PAYLOAD. Ports
// are typed by that name (never by std::type_info, which is not reliable across
// shared objects), so adding a payload type touches neither the scheduler nor
// the graph validator. Payloads are immutable once emitted and shared by
// reference: a packet holds a shared_ptr<const void> to the value.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string_view>

namespace mspipe {

/// Specialised by MSPIPE_PAYLOAD for every payload type.
template <class T>
struct PayloadName;

/// The port type that accepts any payload (generic sinks, recorders).
inline constexpr std::string_view kAnyType = "*";

/// The stable type name of T, e.g. "mspipe.Frame".
template <class T>
constexpr std::string_view payload_name() {
  return PayloadName<T>::value;
}

/// One emitted value on its way to the consumers of an output port.
struct Packet {
  std::shared_ptr<const void> data;                             ///< the payload, immutable
  std::string_view type;                                        ///< its payload type name
  double timestamp = std::numeric_limits<double>::quiet_NaN();  ///< seconds; NaN when unstamped

  bool has_timestamp() const { return !std::isnan(timestamp); }

  template <class T>
  static Packet of(std::shared_ptr<const T> value, double t = std::numeric_limits<double>::quiet_NaN()) {
    return Packet{std::static_pointer_cast<const void>(std::move(value)), payload_name<T>(), t};
  }
};

}  // namespace mspipe

/// Gives a payload type its stable name. Use at global scope, once per type,
/// in the header that defines the type. Names are "<project>.<Type>".
#define MSPIPE_PAYLOAD(TYPE, NAME)                  \
  namespace mspipe {                                \
  template <>                                       \
  struct PayloadName<TYPE> {                        \
    static constexpr std::string_view value = NAME; \
  };                                                \
  }
