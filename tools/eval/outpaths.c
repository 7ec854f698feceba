#include "outpaths.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int ev_out_dir(const char *dir, char *err, size_t err_bytes)
{
    char buf[PATH_MAX];
    struct stat st;
    if (snprintf(buf, sizeof buf, "%s", dir) >= (int)sizeof buf || !buf[0]) {
        snprintf(err, err_bytes, "output folder '%.200s': empty or too long", dir);
        return -1;
    }
    for (char *p = buf + 1;; p++) {
        if (*p != '/' && *p != '\0')
            continue;
        char c = *p;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
            snprintf(err, err_bytes, "cannot make output folder %s: %s", buf, strerror(errno));
            return -1;
        }
        *p = c;
        if (c == '\0')
            break;
    }
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        snprintf(err, err_bytes, "output folder %s: %s", dir, strerror(stat(dir, &st) != 0 ? errno : ENOTDIR));
        return -1;
    }
    if (access(dir, W_OK | X_OK) != 0) {
        snprintf(err, err_bytes, "output folder %s: not writable (%s)", dir, strerror(errno));
        return -1;
    }
    return 0;
}

int ev_out_file(const char *path, char *err, size_t err_bytes)
{
    char dir[PATH_MAX];
    struct stat st;
    if (snprintf(dir, sizeof dir, "%s", path) >= (int)sizeof dir || !dir[0]) {
        snprintf(err, err_bytes, "output file '%.200s': empty or too long", path);
        return -1;
    }
    char *slash = strrchr(dir, '/');
    if (slash == dir)
        slash[1] = '\0';
    else if (slash)
        *slash = '\0';
    if (ev_out_dir(slash ? dir : ".", err, err_bytes) != 0)
        return -1;
    if (stat(path, &st) == 0 && (S_ISDIR(st.st_mode) || access(path, W_OK) != 0)) {
        snprintf(err, err_bytes, "output file %s: %s", path, S_ISDIR(st.st_mode) ? "is a folder" : "not writable");
        return -1;
    }
    return 0;
}
