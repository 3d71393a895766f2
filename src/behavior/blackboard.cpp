#include "safeform/behavior/blackboard.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <type_traits>

#include "safeform/core/error.hpp"

namespace safeform::behavior {

std::string_view to_string(PortType type) {
  switch (type) {
    case PortType::Double: return "double";
    case PortType::Int: return "int";
    case PortType::Bool: return "bool";
    case PortType::String: return "std::string";
  }
  return "unknown";
}

PortType type_of(const PortValue& value) {
  return static_cast<PortType>(value.index());  // the variant lists the types in PortType order
}

namespace {

/// The whole of `text` as a number of type T, or nullopt (nan is no port value; inf is, as in
/// "never").
template <class T>
std::optional<PortValue> parse_number(std::string_view text) {
  T value{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isnan(value)) return std::nullopt;
  }
  return value;
}

}  // namespace

std::optional<PortValue> parse_port_value(PortType type, std::string_view text) {
  switch (type) {
    case PortType::Double: return parse_number<double>(text);
    case PortType::Int: return parse_number<int>(text);
    case PortType::Bool:
      if (text == "true" || text == "True" || text == "TRUE" || text == "1") return true;
      if (text == "false" || text == "False" || text == "FALSE" || text == "0") return false;
      return std::nullopt;
    case PortType::String: return std::string(text);
  }
  return std::nullopt;
}

std::shared_ptr<Blackboard> Blackboard::create(std::shared_ptr<Blackboard> parent) {
  return std::shared_ptr<Blackboard>(new Blackboard(std::move(parent)));
}

template <class Self>
std::pair<Self*, std::string> Blackboard::resolve(Self* self, const std::string& key) {
  Self* board = self;
  std::string name = key;
  while (true) {
    if (auto remap = board->remapping_.find(name); remap != board->remapping_.end()) {
      name = remap->second;
      board = board->parent_.get();
      continue;
    }
    if (board->autoremap_ && board->parent_ && !board->entries_.contains(name)) {
      board = board->parent_.get();
      continue;
    }
    return {board, name};
  }
}

void Blackboard::set(const std::string& key, PortValue value) {
  auto [board, name] = resolve(this, key);
  auto& entries = board->entries_;
  auto entry = entries.find(name);
  if (entry == entries.end()) {
    entries.emplace(name, std::move(value));
    return;
  }
  const PortType existing = type_of(entry->second);
  if (type_of(value) == existing) {
    entry->second = std::move(value);
    return;
  }
  if (const std::string* text = std::get_if<std::string>(&value)) {
    if (auto parsed = parse_port_value(existing, *text)) {
      entry->second = std::move(*parsed);
      return;
    }
  }
  if (existing == PortType::Double && type_of(value) == PortType::Int) {
    entry->second = static_cast<double>(std::get<int>(value));
    return;
  }
  throw Error(fmt::format("blackboard entry '{}' holds a {}; cannot write a {}", key,
                          to_string(existing), to_string(type_of(value))));
}

const PortValue* Blackboard::find(const std::string& key) const {
  const auto [board, name] = resolve(this, key);
  const auto entry = board->entries_.find(name);
  return entry == board->entries_.end() ? nullptr : &entry->second;
}

void Blackboard::add_remapping(const std::string& key, const std::string& parent_key) {
  if (!parent_) throw Error(fmt::format("blackboard key '{}' cannot be remapped: no parent", key));
  remapping_[key] = parent_key;
}

Blackboard& Blackboard::root() {
  Blackboard* board = this;
  while (board->parent_) board = board->parent_.get();
  return *board;
}

}  // namespace safeform::behavior
