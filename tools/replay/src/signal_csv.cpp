#include "flyshift/replay/signal_csv.hpp"

#include <array>
#include <cstdio>

#include "flyshift/dbc/signal_codec.hpp"

namespace flyshift::replay {

bool SignalCsv::select(const dbc::Database& database, const std::vector<std::string>& specs,
                       std::string& error) {
  for (const std::string& spec : specs) {
    const std::size_t dot = spec.find('.');
    const std::string message_name = spec.substr(0, dot);
    const dbc::Message* message = database.find_message(message_name);
    if (message == nullptr) {
      error = "--signals: '";
      error.append(spec).append("': no message '").append(message_name).append("' in the DBC");
      return false;
    }
    const bool tcu_sends = message->transmitter == "TCU";
    const auto add = [&](const dbc::Signal& signal) {
      columns_.push_back({message, &signal, false, std::nullopt});
      if (tcu_sends) columns_.push_back({message, &signal, true, std::nullopt});
    };
    if (dot == std::string::npos) {
      for (const dbc::Signal& signal : message->signals)
        add(signal);
      continue;
    }
    const dbc::Signal* signal = message->find_signal(spec.substr(dot + 1));
    if (signal == nullptr) {
      error = "--signals: '";
      error.append(spec).append("': message ").append(message_name).append(" has no signal '");
      error.append(spec.substr(dot + 1)).append("'");
      return false;
    }
    add(*signal);
  }
  if (columns_.empty()) {
    error = "--signals: no signal selected";
    return false;
  }
  return true;
}

bool SignalCsv::open(const std::string& path, std::string& error) {
  if (!file_.open(path, error)) return false;
  std::string header = "t_s";
  for (const Column& column : columns_) {
    header += ',' + column.message->name + '.' + column.signal->name;
    if (column.replayed) header += "@replay";
  }
  header += '\n';
  file_.write(header);
  return true;
}

void SignalCsv::take(const hal::CanFrame& frame, bool replayed, bool& changed) {
  for (Column& column : columns_) {
    if (column.replayed != replayed || column.message->id != frame.id ||
        column.message->is_extended != frame.is_extended() ||
        frame.length < column.message->length_bytes) {
      continue;
    }
    const double value = dbc::raw_bits_to_physical(
        *column.signal, dbc::extract_raw_bits(frame.payload(), *column.signal));
    column.value = value;
    changed = true;
  }
}

void SignalCsv::step(const StepView& view, std::int64_t log_start_ns) {
  bool changed = false;
  for (const hal::CanFrame& frame : view.inputs)
    take(frame, false, changed);
  for (const hal::CanFrame& frame : view.recorded)
    take(frame, false, changed);
  for (const hal::CanFrame& frame : view.replayed)
    take(frame, true, changed);
  if (!changed) return;
  std::array<char, 48> number{};
  std::snprintf(number.data(), number.size(), "%.6f",
                static_cast<double>(view.now_ns - log_start_ns) * 1e-9);
  row_ = number.data();
  for (const Column& column : columns_) {
    row_ += ',';
    if (column.value) {
      std::snprintf(number.data(), number.size(), "%.10g", *column.value);
      row_ += number.data();
    }
  }
  row_ += '\n';
  file_.write(row_);
}

bool SignalCsv::commit(std::string& error) {
  return file_.commit(error);
}

}  // namespace flyshift::replay
