#pragma once
// INTERRAP_UNDER_ASAN: 1 in a build with AddressSanitizer (GCC's -fsanitize=address defines
// __SANITIZE_ADDRESS__, Clang answers __has_feature), else 0. Under it freed blocks wait in the
// sanitizer's quarantine (256 MiB by default) and stay resident: a test of the resident set must ask
// the heap in use instead, or nothing.
#if defined(__SANITIZE_ADDRESS__)
#define INTERRAP_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define INTERRAP_UNDER_ASAN 1
#endif
#endif
#ifndef INTERRAP_UNDER_ASAN
#define INTERRAP_UNDER_ASAN 0
#endif
