/* jobid.c: see jobid.h. getrandom() blocks only until the kernel's pool is
 * first initialised (at boot), never afterwards. */
#include "jobid.h"

#include <errno.h>
#include <string.h>
#include <sys/random.h>

int dls_id_new(char id[DLS_ID_LEN + 1], dl_err *err)
{
    unsigned char raw[DLS_ID_LEN / 2];
    size_t got = 0;
    while (got < sizeof raw) {
        ssize_t n = getrandom(raw + got, sizeof raw - got, 0);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            return dl_err_set(err, DL_EIO, "getrandom: %s",
                              n < 0 ? strerror(errno) : "no bytes");
        got += (size_t)n;
    }
    static const char hex[] = "0123456789abcdef";
    for (size_t i = 0; i < sizeof raw; i++) {
        id[2 * i] = hex[raw[i] >> 4];
        id[2 * i + 1] = hex[raw[i] & 15];
    }
    id[DLS_ID_LEN] = '\0';
    return DL_OK;
}

int dls_id_valid(const char *s)
{
    if (s == NULL)
        return 0;
    for (int i = 0; i < DLS_ID_LEN; i++) {
        char c = s[i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')))
            return 0;
    }
    return s[DLS_ID_LEN] == '\0';
}
