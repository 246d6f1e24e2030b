// meshmatch — typed errors shared by the library, the CLI and the WASM bindings.
//
// Every failure that a user can cause (bad file, bad argument, a mesh the numerics
// cannot handle) is reported as a meshmatch::Error carrying an ErrorKind. The kind's
// string name (kind_name) is part of the public contract: the CLI prints it in
// {"error":"…","kind":"…"} and the JS API rejects promises with the same kind.
#pragma once

#include <stdexcept>
#include <string>

namespace meshmatch {

enum class ErrorKind {
  Usage,         // "usage": bad command line / option value (CLI exit 2)
  Io,            // "io": file cannot be opened or read
  Parse,         // "parse": the bytes are not a valid file of the claimed format
  InvalidMesh,   // "invalid_mesh": parsed, but not a usable surface (empty, NaN, bad index, ...)
  Unsupported,   // "unsupported": valid file using a feature we do not implement (Draco, ...)
  TooLarge,      // "too_large": input or request exceeds a documented limit
  Numerical,     // "numerical": a factorization / eigensolver failed to converge
  Cancelled,     // "cancelled": the caller asked to stop
};

inline const char* kind_name(ErrorKind k) {
  switch (k) {
    case ErrorKind::Usage: return "usage";
    case ErrorKind::Io: return "io";
    case ErrorKind::Parse: return "parse";
    case ErrorKind::InvalidMesh: return "invalid_mesh";
    case ErrorKind::Unsupported: return "unsupported";
    case ErrorKind::TooLarge: return "too_large";
    case ErrorKind::Numerical: return "numerical";
    case ErrorKind::Cancelled: return "cancelled";
  }
  return "unknown";
}

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  const char* kind_name() const { return meshmatch::kind_name(kind_); }

 private:
  ErrorKind kind_;
};

}  // namespace meshmatch
