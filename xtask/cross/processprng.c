/* bcryptprimitives.dll for wine 8.0, which lacks ProcessPrng (Windows 10 and later have it; the
 * Rust standard library's random seeding imports it): the same bytes from BCryptGenRandom.
 * Placed beside the test driver only (tests/test_cross_platform.py); never shipped. */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x40000000 ? 0x40000000 : (ULONG)len;
        if (BCryptGenRandom(NULL, data, n, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) return FALSE;
        data += n;
        len -= n;
    }
    return TRUE;
}
