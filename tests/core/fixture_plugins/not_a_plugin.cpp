// A shared object on the plugin path that exports no bearnav descriptor.
extern "C" __attribute__((visibility("default"))) int some_unrelated_function() { return 42; }
