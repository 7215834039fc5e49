// The one list of error codes: every `code` an error (or a result's status) can carry, in the
// core, the binding, the worker, the library and the CLI. wasm/tools/native_registry_json.cpp
// writes it to web/src/generated/error-codes.json for JavaScript (web/src/lib/errors.js);
// tests/native/error_codes_test.cpp holds the core's sources to it and tests/js/errors.test.js
// the JavaScript sources and the bound errorCodes().
#pragma once

namespace jointfit {

/// Who raises a code: a result's status (util/status.h statusCode), a reader, the binding, or
/// the JavaScript side (library, worker, CLI, teaching mode).
enum class ErrorSource { Status, Reader, Binding, JavaScript };
inline const char* errorSourceName(ErrorSource s) {
  return s == ErrorSource::Status ? "status" : s == ErrorSource::Reader ? "reader" : s == ErrorSource::Binding ? "binding" : "js";
}

struct ErrorCodeInfo {
  const char* code;
  ErrorSource source;
  const char* meaning;
};

constexpr ErrorCodeInfo kErrorCodes[] = {
    // Results' statuses (util/status.h).
    {"ok", ErrorSource::Status, "the method gave an answer"},
    {"invalid-input", ErrorSource::Status, "malformed request: unknown marker or method, bad frame range or option, shapes that disagree"},
    {"too-few-markers", ErrorSource::Status, "a segment has fewer than 3 (visible) markers"},
    {"collinear-markers", ErrorSource::Status, "a segment's markers are (nearly) collinear: no orientation"},
    {"too-few-frames", ErrorSource::Status, "fewer usable frames (or frame pairs) than the method needs"},
    {"no-rotation", ErrorSource::Status, "the relative motion has (almost) no rotation"},
    {"not-a-hinge", ErrorSource::Status, "an axis method saw rotation about more than one axis"},
    {"ill-conditioned", ErrorSource::Status, "the least-squares system has no unique solution"},
    {"not-converged", ErrorSource::Status, "an iterative fit stopped without converging"},
    // Readers (readers/recording.h).
    {"empty", ErrorSource::Reader, "the file holds no data"},
    {"truncated", ErrorSource::Reader, "the file ends before the data it announces"},
    {"not-c3d", ErrorSource::Reader, "not a C3D file"},
    {"bad-header", ErrorSource::Reader, "a header or parameter section the reader cannot use"},
    {"too-large", ErrorSource::Reader, "the file announces more frames, markers or columns than the reader accepts"},
    {"no-markers", ErrorSource::Reader, "the file has no marker trajectories"},
    {"unknown-format", ErrorSource::Reader, "the content matches no supported format"},
    {"bad-number", ErrorSource::Reader, "a value that is not a number where one is needed"},
    // Any bound call.
    {"out-of-memory", ErrorSource::Binding, "the data does not fit in memory (the only code for running out of it)"},
    {"no-trial", ErrorSource::Binding, "a kept-trial handle that is not open (released, or the worker restarted): load the file again"},
    {"unsupported", ErrorSource::Reader, "a C3D file this project can read but cannot rewrite safely with virtual markers added"},
    {"no-suggestion", ErrorSource::Binding, "no two rigid clusters that move as a joint were found (the error lists the clusters found)"},
    {"no-hip-check", ErrorSource::Binding, "two hip centres cannot be compared: a centre or the pelvis landmarks are missing"},
    {"unexpected-error", ErrorSource::Binding, "the core caught an exception it did not expect (a bug); the module is still usable"},
    {"internal", ErrorSource::JavaScript, "a trap or an exception that escaped the core: the worker is replaced (reserved for this)"},
    // JavaScript.
    {"module-load", ErrorSource::JavaScript, "the WebAssembly module could not be loaded"},
    {"io", ErrorSource::JavaScript, "a file could not be read or written: by the command line, or a file the page was reading from a source (moved or changed meanwhile)"},
    {"busy", ErrorSource::JavaScript, "a reproduction grid is already running in this pool"},
    {"cancelled", ErrorSource::JavaScript, "the caller cancelled the computation (worker or grid)"},
    {"worker-crashed", ErrorSource::JavaScript, "the computation worker stopped (it is replaced)"},
    {"perpendicular", ErrorSource::JavaScript, "teaching mode's live trial: an estimate perpendicular to the true axis misses the Eq. 3 planes"},
};

inline bool isErrorCode(const char* code) {
  for (const ErrorCodeInfo& e : kErrorCodes) {
    const char *a = e.code, *b = code;
    while (*a && *a == *b) ++a, ++b;
    if (*a == *b) return true;
  }
  return false;
}

}  // namespace jointfit
