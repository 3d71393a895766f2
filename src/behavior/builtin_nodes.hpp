#pragma once
// Built-in control, decorator and leaf nodes (internal to the behavior module).

namespace safeform::behavior {

class Factory;

/// Registers Sequence, Fallback, ReactiveSequence, ReactiveFallback, SequenceWithMemory,
/// Inverter, ForceSuccess, ForceFailure, AlwaysSuccess and AlwaysFailure as built-ins.
void register_builtin_nodes(Factory& factory);

}  // namespace safeform::behavior
