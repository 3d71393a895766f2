#pragma once
/// @file
/// Typed port values and the blackboard that behavior-tree nodes share (BehaviorTree.CPP v4
/// semantics, ../shared/design/behavior-tree.md §A.3).

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace safeform::behavior {

/// The types a port or blackboard entry may hold.
enum class PortType : std::uint8_t { Double, Int, Bool, String };

/// A port or blackboard value.
using PortValue = std::variant<double, int, bool, std::string>;

/// The PortType of a C++ type (double, int, bool or std::string).
template <class T>
constexpr PortType port_type_of() {
  if constexpr (std::is_same_v<T, double>) return PortType::Double;
  if constexpr (std::is_same_v<T, int>) return PortType::Int;
  if constexpr (std::is_same_v<T, bool>) return PortType::Bool;
  if constexpr (std::is_same_v<T, std::string>) return PortType::String;
}

/// The type's name as BehaviorTree.CPP writes it in a TreeNodesModel ("double", "std::string").
[[nodiscard]] std::string_view to_string(PortType type);

/// The PortType a value holds.
[[nodiscard]] PortType type_of(const PortValue& value);

/// Parses text the way BehaviorTree.CPP's convertFromString does: a whole-string number for
/// double and int, true/True/TRUE/1 and false/False/FALSE/0 for bool, the text itself for a string.
/// Returns nullopt if the text does not parse as the type.
[[nodiscard]] std::optional<PortValue> parse_port_value(PortType type, std::string_view text);

/// Converts a value to T: the same type, an int to a double, or a string parsed as T.
template <class T>
[[nodiscard]] std::optional<T> convert_port_value(const PortValue& value) {
  if (const T* same = std::get_if<T>(&value)) return *same;
  if constexpr (std::is_same_v<T, double>) {
    if (const int* as_int = std::get_if<int>(&value)) return static_cast<double>(*as_int);
  }
  if (const std::string* text = std::get_if<std::string>(&value)) {
    if (auto parsed = parse_port_value(port_type_of<T>(), *text)) return std::get<T>(*parsed);
  }
  return std::nullopt;
}

/// Typed key–value storage shared by the nodes of one tree. A SubTree gets a child blackboard whose
/// keys may be remapped to keys of its parent, and with autoremap every key it does not hold falls
/// through to the parent under the same name.
class Blackboard {
 public:
  /// A new blackboard; `parent` is the blackboard of the enclosing tree (or null for the root).
  static std::shared_ptr<Blackboard> create(std::shared_ptr<Blackboard> parent = nullptr);

  /// Writes `value` under `key` (following remapping). An entry keeps the type it was first
  /// written with; a string is converted to it.
  /// @throws safeform::Error if the value has another type and does not convert.
  void set(const std::string& key, PortValue value);

  /// The entry under `key` (following remapping), or null if none was written.
  [[nodiscard]] const PortValue* find(const std::string& key) const;

  /// The entry converted to T, or nullopt if absent or not convertible.
  template <class T>
  [[nodiscard]] std::optional<T> get(const std::string& key) const {
    const PortValue* value = find(key);
    if (value == nullptr) return std::nullopt;
    return convert_port_value<T>(*value);
  }

  /// Makes `key` of this blackboard an alias of `parent_key` in the parent.
  void add_remapping(const std::string& key, const std::string& parent_key);
  /// With autoremap, keys this blackboard does not hold are the parent's keys of the same name.
  void enable_autoremap(bool enabled) { autoremap_ = enabled; }
  /// The blackboard at the top of the parent chain.
  [[nodiscard]] Blackboard& root();

 private:
  explicit Blackboard(std::shared_ptr<Blackboard> parent) : parent_(std::move(parent)) {}
  /// The blackboard and key an access to `key` resolves to.
  template <class Self>
  [[nodiscard]] static std::pair<Self*, std::string> resolve(Self* self, const std::string& key);

  std::shared_ptr<Blackboard> parent_;
  std::map<std::string, PortValue, std::less<>> entries_;
  std::map<std::string, std::string, std::less<>> remapping_;
  bool autoremap_ = false;
};

}  // namespace safeform::behavior
