// The server inside another program (docs/design.md §2.1.1): a C interface
// for a runtime that loads libdemogym_embedded.so (the Python package's
// in-process embedded server, through ctypes). The server binds
// inproc://demogym-embedded-<n> in a ZeroMQ context of its own; a client
// reaches it by making its socket in that context (pyzmq's
// zmq.Context.shadow of demogym_embedded_context), so a request and its
// reply cross no ZeroMQ I/O thread: the client's thread hands the request
// to the front end, the front end the reply to the client's thread.
#ifndef DEMOGYM_SERVER_EMBEDDED_H_
#define DEMOGYM_SERVER_EMBEDDED_H_

#include <stddef.h>

#define DEMOGYM_EMBEDDED_API __attribute__((visibility("default")))

#ifdef __cplusplus
extern "C" {
#endif

// Starts a server with `threads` workers (0: one per core) and no log lines;
// its threads block every signal, so the host program's handlers run on its
// own threads. Returns the server, or null with the reason in
// error[0, error_size) (NUL-terminated).
DEMOGYM_EMBEDDED_API void* demogym_embedded_start(int threads, char* error, size_t error_size);

// The endpoint the server is bound to (valid until demogym_embedded_stop).
DEMOGYM_EMBEDDED_API const char* demogym_embedded_endpoint(void* server);

// The ZeroMQ context (a void* of libzmq's) a client's socket must be made in.
DEMOGYM_EMBEDDED_API void* demogym_embedded_context(void* server);

// Stops the server, joins its threads and frees it. Every socket made in its
// context must be closed first (libzmq's zmq_ctx_term waits for them).
DEMOGYM_EMBEDDED_API void demogym_embedded_stop(void* server);

#ifdef __cplusplus
}
#endif

#endif  // DEMOGYM_SERVER_EMBEDDED_H_
