/* silo-lmp: the LAMMPS plugin loader's C interface, declared by us because the
   PyPI wheel does not ship lammpsplugin.h.  Layout per the LAMMPS manual
   ("Writing plugins"): version, style, name, info, author, creator, handle.
   Copyright (C) 2026 the silo-lmp developers.  GPL-2.0-or-later.              */

#ifndef SILO_PLUGIN_ABI_H
#define SILO_PLUGIN_ABI_H

extern "C" {
// pair and command styles: creator(LAMMPS *)
typedef void *(silo_lammpsplugin_factory1) (void *);
// fix and compute styles: creator(LAMMPS *, int narg, char **arg)
typedef void *(silo_lammpsplugin_factory2) (void *, int, char **);

typedef struct {
  const char *version;    // LAMMPS version string the plugin was built for
  const char *style;      // "pair", "fix", "compute", "command", ...
  const char *name;       // style name as used in an input deck
  const char *info;       // one-line description
  const char *author;
  union {
    silo_lammpsplugin_factory1 *v1;
    silo_lammpsplugin_factory2 *v2;
  } creator;
  void *handle;    // dlopen() handle, passed through from the loader
} silo_lammpsplugin_t;

typedef void (*silo_lammpsplugin_regfunc)(silo_lammpsplugin_t *, void *);

// entry point looked up by LAMMPS's "plugin load" and LAMMPS_PLUGIN_PATH
void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
