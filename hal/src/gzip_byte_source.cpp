#include <zlib.h>

#include <array>
#include <limits>
#include <string>

#include "flyshift/hal/byte_source.hpp"

namespace flyshift::hal {

struct GzipByteSource::State {
  z_stream stream{};
  bool initialised = false;
  bool input_ended = false;
  bool member_ended = false;  // the last inflate() ended a gzip member
  std::array<unsigned char, std::size_t{1} << 18U> input{};
};

GzipByteSource::GzipByteSource(std::unique_ptr<ByteSource> compressed, std::string name)
    : compressed_(std::move(compressed)),
      name_(std::move(name)),
      state_(std::make_unique<State>()) {
  // 15 + 16: a gzip wrapper (not zlib, not raw deflate), the largest window.
  if (inflateInit2(&state_->stream, 15 + 16) != Z_OK) {
    set_error(name_ + ": cannot start the gzip decompressor");
    return;
  }
  state_->initialised = true;
}

GzipByteSource::~GzipByteSource() {
  if (state_->initialised) inflateEnd(&state_->stream);
}

std::size_t GzipByteSource::read(std::span<char> out) {
  if (failed() || out.empty()) return 0;
  State& s = *state_;
  const auto capacity =
      static_cast<uInt>(std::min<std::size_t>(out.size(), std::numeric_limits<uInt>::max()));
  s.stream.next_out = reinterpret_cast<Bytef*>(out.data());
  s.stream.avail_out = capacity;
  while (s.stream.avail_out == capacity) {
    if (s.stream.avail_in == 0 && !s.input_ended) {
      const std::size_t got =
          compressed_->read({reinterpret_cast<char*>(s.input.data()), s.input.size()});
      if (compressed_->failed()) {
        set_error(compressed_->error());
        return 0;
      }
      s.input_ended = got == 0;
      s.stream.next_in = s.input.data();
      s.stream.avail_in = static_cast<uInt>(got);
    }
    if (s.stream.avail_in == 0 && s.input_ended) {
      if (!s.member_ended) set_error(name_ + ": truncated gzip stream (it ends mid-member)");
      break;
    }
    if (s.member_ended) {  // another member follows (concatenated gzip files)
      if (inflateReset(&s.stream) != Z_OK) {
        set_error(name_ + ": cannot restart the gzip decompressor");
        return 0;
      }
      s.member_ended = false;
    }
    const int status = inflate(&s.stream, Z_NO_FLUSH);
    if (status == Z_STREAM_END) {
      s.member_ended = true;
    } else if (status != Z_OK && status != Z_BUF_ERROR) {
      set_error(name_ + ": corrupt gzip data: " +
                (s.stream.msg != nullptr ? std::string(s.stream.msg) : "inflate failed"));
      return 0;
    }
  }
  return capacity - s.stream.avail_out;
}

}  // namespace flyshift::hal
