/* A QEMU TCG plugin (plugin API v1, QEMU 7.2) that counts, for every translation block, how
 * often it ran, and prints one line per block when the guest exits:
 *
 *     tb <start address, hex> <instructions in the block> <times executed>
 *
 * so that instructions can be added up per function (measure.sh does, with the ELF's symbols).
 * The declarations of the plugin API it uses are written out here, so that it builds without
 * QEMU's headers.
 *
 * Build:  gcc -shared -fPIC -O2 -o tbcount.so tbcount.c
 * Run:    qemu-system-arm ... -plugin ./tbcount.so -d plugin -D tb.log -kernel firmware.elf */
#include <inttypes.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t;
struct qemu_plugin_tb;
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *tb, enum qemu_plugin_op op, void *ptr, uint64_t imm);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

/* One record per translation (a block translated again gets a second record: the lines are
 * to be added up by address). Records are never freed or moved: QEMU adds to their counters. */
struct block {
    uint64_t vaddr, insns, execs;
    struct block *next;
};

static struct block *blocks;

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
    (void)id;
    struct block *b = calloc(1, sizeof *b);
    if (b == NULL) {
        qemu_plugin_outs("tbcount: out of memory, counts incomplete\n");
        return;
    }
    b->vaddr = qemu_plugin_tb_vaddr(tb);
    b->insns = qemu_plugin_tb_n_insns(tb);
    b->next = blocks;
    blocks = b;
    qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &b->execs, 1);
}

static void at_exit(qemu_plugin_id_t id, void *p) {
    (void)id; (void)p;
    char buf[96];
    for (const struct block *b = blocks; b != NULL; b = b->next) {
        snprintf(buf, sizeof buf, "tb %" PRIx64 " %" PRIu64 " %" PRIu64 "\n", b->vaddr, b->insns,
                 b->execs);
        qemu_plugin_outs(buf);
    }
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
    (void)info; (void)argc; (void)argv;
    qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
