// Checks that go beyond syntax: layout, ranges, timing and E2E conventions.
#pragma once

#include <vector>

#include "flyshift/dbc/database.hpp"
#include "flyshift/dbc/diagnostics.hpp"

namespace flyshift::dbc {

// Codes of the findings, stable for tests and for filtering:
//   signal-beyond-length (error)  a signal needs more bytes than its message has
//   signal-overlap (error)        two signals that can be present together share a bit
//   float-length (error)          an IEEE float/double signal not 32/64 bits long
//   mux-without-multiplexor (error) a multiplexed signal in a message with no multiplexor
//   fd-length (error)             a length no CAN (FD) frame can have
//   duplicate-message-name (error)
//   e2e-signals (error)           E2EProfile set but no AliveCounter/CRC role signals
//   missing-cycle-time (warning)  no GenMsgCycleTime, or 0
//   range-beyond-raw (warning)    min/max outside what the raw bits can express
//   value-outside-raw (warning)   a value-table entry the raw bits cannot hold
//   enum-without-values (warning) a small unitless integer signal without a value table
//   message-without-signals (note)
[[nodiscard]] std::vector<Diagnostic> lint_database(const Database& database);

}  // namespace flyshift::dbc
