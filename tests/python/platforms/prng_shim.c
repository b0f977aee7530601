/* Test-only bcryptprimitives.dll for Wine 8, which lacks it: Rust's std (Windows 10+) imports
 * ProcessPrng from it for HashMap keys. Real Windows has the DLL; this shim is put beside the
 * FMU's DLL in the test's temporary directory and never shipped. It forwards to RtlGenRandom
 * (advapi32's SystemFunction036), which Wine has. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
