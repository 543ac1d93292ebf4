/* A qemu TCG plugin that counts the guest's executed instructions and prints the count at
 * every entry of the function tsr_rt_pil_mark (targets/pil/pil.c), one "mark N" line each,
 * to the plugin output (stderr), at exit.
 *
 * Counting: every translated block adds its instruction count to one counter as it starts
 * (an inline add, no callback), so the count is exact for code that runs its blocks to the
 * end (no interrupts or faults mid-block, as in the PIL programs) and the same on every run.
 * It counts instructions, not cycles: no pipeline, cache, memory wait state or FPU latency.
 *
 * qemu ships no plugin header in Debian, so the few declarations of its stable plugin C API
 * (version 1, qemu 4.2 on) that this uses are written here. Build: gcc -shared -fPIC. */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
typedef struct qemu_info_t qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void* userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
const char* qemu_plugin_insn_symbol(const struct qemu_plugin_insn* insn);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn* insn);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb* tb, enum qemu_plugin_op op, void* ptr,
                                              uint64_t imm);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn* insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);
void qemu_plugin_outs(const char* string);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static uint64_t count;
static uint64_t* marks;
static size_t n_marks, cap_marks;
static uint64_t mark_vaddr;
static bool have_mark_vaddr;

static void on_mark(unsigned int vcpu, void* udata) {
  (void)vcpu;
  (void)udata;
  if (n_marks == cap_marks) {
    cap_marks = cap_marks ? 2 * cap_marks : 4096;
    marks = realloc(marks, cap_marks * sizeof *marks);
    if (!marks) abort();
  }
  marks[n_marks++] = count;
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &count, n);
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    const uint64_t at = qemu_plugin_insn_vaddr(insn);
    const char* sym = qemu_plugin_insn_symbol(insn);
    /* The function's first instruction: its address once known, else its symbol. */
    const bool entry = have_mark_vaddr ? at == mark_vaddr : (sym && strcmp(sym, "tsr_rt_pil_mark") == 0 && i == 0);
    if (entry) {
      if (!have_mark_vaddr) {
        mark_vaddr = at;
        have_mark_vaddr = true;
      }
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS, NULL);
    }
  }
}

static void on_plugin_exit(qemu_plugin_id_t id, void* udata) {
  (void)id;
  (void)udata;
  char line[64];
  snprintf(line, sizeof line, "marks %zu total %" PRIu64 "\n", n_marks, count);
  qemu_plugin_outs(line);
  for (size_t i = 0; i < n_marks; ++i) {
    snprintf(line, sizeof line, "mark %" PRIu64 "\n", marks[i]);
    qemu_plugin_outs(line);
  }
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info,
                                                               int argc, char** argv) {
  (void)info;
  for (int i = 0; i < argc; ++i)
    if (strncmp(argv[i], "mark=", 5) == 0) {
      mark_vaddr = strtoull(argv[i] + 5, NULL, 0);
      have_mark_vaddr = true;
    }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_plugin_exit, NULL);
  return 0;
}
