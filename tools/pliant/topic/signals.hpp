#pragma once
// SIGINT/SIGTERM end the long-running topic commands (echo, hz, bw) cleanly: they finish
// the current line, delete their DDS entities and exit with their normal status.

namespace pliant::topic {

/// Installs handlers that only set a flag (idempotent).
void install_stop_handlers();
/// True once SIGINT or SIGTERM arrived.
bool stop_requested();

}  // namespace pliant::topic
