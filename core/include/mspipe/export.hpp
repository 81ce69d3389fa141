// Symbol visibility for the core library. Plugins are built with hidden
// visibility; everything they use from the core must be exported explicitly.
#pragma once

#define MSPIPE_API __attribute__((visibility("default")))
#define MSPIPE_LOCAL __attribute__((visibility("hidden")))
