/* hdp-keys: makes and changes a cell's keys and its access list.
 *
 *   hdp-keys init DIR                  the robot's principals, a key file each, the keyring
 *   hdp-keys add DIR NAME RIGHTS       a new principal (a tablet, a tool): RIGHTS like ask,teach
 *   hdp-keys allow DIR NAME RIGHTS     changes what NAME may do
 *   hdp-keys rotate DIR NAME           a new key for NAME (its key file and the keyring)
 *   hdp-keys revoke DIR NAME           NAME's messages are refused from now on; its id stays taken
 *   hdp-keys export DIR OUT NAME...    NAME's key files and the keyring, for another host
 *   hdp-keys list DIR                  the access list (no keys)
 *
 * Every file is written mode 0600; running processes take a change on a
 * restart (the recognizer also on SIGHUP). docs/security.md */
#include <errno.h>
#include <inttypes.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "robot/auth.h"

static const struct {
    const char *name;
    const char *rights;
} DEFAULT_CELL[] = {
    {"recognizer", "result,share"},
    {"scene", "ask,teach,look,objects"},
    {"controller", "sim,status,drive"},
    {"sim", "sense,feedback"},
    {"teacher", "ask,teach,task"},
    {"user", "ask,teach,task,sim"},
};

static int die(const char *what)
{
    fprintf(stderr, "hdp-keys: %s\n", what);
    return 1;
}

static void path_of(char *out, size_t cap, const char *dir, const char *name)
{
    snprintf(out, cap, "%s/%s", dir, name);
}

static int save_key(const char *dir, const robot_auth_principal *p)
{
    robot_auth_key k;
    robot_auth_why why;
    char path[512], file[64];
    memset(&k, 0, sizeof k);
    snprintf(k.name, sizeof k.name, "%s", p->name);
    k.id = p->id;
    memcpy(k.key, p->key, sizeof k.key);
    snprintf(file, sizeof file, "%s.key", p->name);
    path_of(path, sizeof path, dir, file);
    robot_auth_status s = robot_auth_key_save(path, &k, &why);
    sodium_memzero(&k, sizeof k);
    return s == ROBOT_AUTH_E_OK ? 0 : die(why.text);
}

static int load_ring(const char *dir, robot_auth_keyring *r)
{
    char path[512];
    robot_auth_why why;
    path_of(path, sizeof path, dir, "keyring");
    return robot_auth_keyring_load(path, r, &why) == ROBOT_AUTH_E_OK ? 0 : die(why.text);
}

static int save_ring(const char *dir, const robot_auth_keyring *r)
{
    char path[512];
    robot_auth_why why;
    path_of(path, sizeof path, dir, "keyring");
    return robot_auth_keyring_save(path, r, &why) == ROBOT_AUTH_E_OK ? 0 : die(why.text);
}

static int add(robot_auth_keyring *r, const char *name, const char *rights)
{
    robot_auth_principal p;
    memset(&p, 0, sizeof p);
    if (strlen(name) >= sizeof p.name || robot_auth_find_name(r, name))
        return die("that name is taken (or longer than 31 bytes)");
    if (r->n == ROBOT_AUTH_MAX_PRINCIPALS)
        return die("the keyring is full");
    if (robot_auth_rights_parse(rights, &p.rights) != 0)
        return die("unknown right: use ask,teach,task,sim,look,result,objects,sense,status,drive,feedback,share");
    snprintf(p.name, sizeof p.name, "%s", name);
    for (uint32_t i = 0; i < r->n; i++)
        p.id = r->p[i].id > p.id ? r->p[i].id : p.id;
    p.id++;
    crypto_auth_keygen(p.key);
    r->p[r->n++] = p;
    return 0;
}

static int cmd_init(const char *dir)
{
    robot_auth_keyring *r = calloc(1, sizeof *r);
    char path[512];
    path_of(path, sizeof path, dir, "keyring");
    struct stat st;
    if (!r)
        return die("out of memory");
    if (stat(path, &st) == 0)
        return die("the directory already holds a keyring; rotate or add instead");
    if (mkdir(dir, 0700) != 0 && errno != EEXIST)
        return die(strerror(errno));
    int rc = 0;
    for (size_t i = 0; !rc && i < sizeof DEFAULT_CELL / sizeof DEFAULT_CELL[0]; i++)
        rc = add(r, DEFAULT_CELL[i].name, DEFAULT_CELL[i].rights);
    for (uint32_t i = 0; !rc && i < r->n; i++)
        rc = save_key(dir, &r->p[i]);
    rc = rc ? rc : save_ring(dir, r);
    sodium_memzero(r, sizeof *r);
    free(r);
    return rc;
}

/* Loads DIR's keyring, applies one change to NAME, saves what changed. */
static int cmd_change(const char *verb, const char *dir, const char *name, const char *rights)
{
    robot_auth_keyring *r = calloc(1, sizeof *r);
    if (!r || load_ring(dir, r) != 0)
        return 1;
    int rc = 0;
    robot_auth_principal *p = robot_auth_find_name(r, name);
    if (strcmp(verb, "add") == 0) {
        rc = add(r, name, rights);
        p = rc ? NULL : &r->p[r->n - 1];
        rc = rc ? rc : save_key(dir, p);
    } else if (!p) {
        rc = die("no such principal in the keyring");
    } else if (strcmp(verb, "allow") == 0) {
        rc = robot_auth_rights_parse(rights, &p->rights) == 0 ? 0 : die("unknown right");
        p->revoked = 0;
    } else if (strcmp(verb, "rotate") == 0) {
        crypto_auth_keygen(p->key);
        rc = save_key(dir, p);
    } else { /* revoke */
        p->revoked = 1;
        crypto_auth_keygen(p->key); /* the old key verifies nothing any more */
    }
    rc = rc ? rc : save_ring(dir, r);
    sodium_memzero(r, sizeof *r);
    free(r);
    return rc;
}

static int cmd_list(const char *dir)
{
    robot_auth_keyring *r = calloc(1, sizeof *r);
    if (!r || load_ring(dir, r) != 0)
        return 1;
    for (uint32_t i = 0; i < r->n; i++) {
        char rights[160];
        robot_auth_rights_format(r->p[i].rights, rights, sizeof rights);
        printf("%-16s id %-4" PRIu32 " %s\n", r->p[i].name, r->p[i].id,
               r->p[i].revoked ? "revoked" : rights);
    }
    sodium_memzero(r, sizeof *r);
    free(r);
    return 0;
}

static int cmd_export(const char *dir, const char *out, char **names, int n)
{
    robot_auth_keyring *r = calloc(1, sizeof *r);
    if (!r || load_ring(dir, r) != 0)
        return 1;
    int rc = mkdir(out, 0700) != 0 && errno != EEXIST ? die(strerror(errno)) : 0;
    for (int i = 0; !rc && i < n; i++) {
        const robot_auth_principal *p = robot_auth_find_name(r, names[i]);
        rc = p ? save_key(out, p) : die("no such principal in the keyring");
    }
    rc = rc ? rc : save_ring(out, r);
    sodium_memzero(r, sizeof *r);
    free(r);
    return rc;
}

static int usage(void)
{
    fputs("usage: hdp-keys init DIR | add DIR NAME RIGHTS | allow DIR NAME RIGHTS |\n"
          "       rotate DIR NAME | revoke DIR NAME | export DIR OUT NAME... | list DIR\n"
          "rights: ask,teach,task,sim,look,result,objects,sense,status,drive,feedback,share\n",
          stderr);
    return 2;
}

int main(int argc, char **argv)
{
    if (argc < 3)
        return usage();
    if (sodium_init() < 0)
        return die("libsodium failed to start");
    umask(077);
    const char *verb = argv[1];
    if (strcmp(verb, "init") == 0 && argc == 3)
        return cmd_init(argv[2]);
    if (strcmp(verb, "list") == 0 && argc == 3)
        return cmd_list(argv[2]);
    if ((strcmp(verb, "add") == 0 || strcmp(verb, "allow") == 0) && argc == 5)
        return cmd_change(verb, argv[2], argv[3], argv[4]);
    if ((strcmp(verb, "rotate") == 0 || strcmp(verb, "revoke") == 0) && argc == 4)
        return cmd_change(verb, argv[2], argv[3], NULL);
    if (strcmp(verb, "export") == 0 && argc >= 5)
        return cmd_export(argv[2], argv[3], argv + 4, argc - 4);
    return usage();
}
