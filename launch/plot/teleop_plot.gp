# teleop_plot.gp: the figure of a teleoperation run — stacked panels sharing
# the time axis (positions, forces, function errors), in the style of the
# thesis's bilateral figures 4-14 … 4-18. The figure's contract is in
# launch/include/teleop/launch/plot.hpp.
#
# launch/src/plot.cpp reads the run's trace, decides which panels and series
# this run has, writes their samples to a data file and runs
#     gnuplot -e "name=value" … teleop_plot.gp
# with the variables below. How the figure looks is decided here.
#
#   datafile       whitespace-separated columns: 1 = t [s], then series k in
#                  column k+1, already in its panel's unit (mm, N); NaN = gap
#   outfile        the PNG to write
#   figure_title   the title line (plain text)
#   figure_note    small print in the bottom-right corner (plain text)
#   tmin, tmax     the time axis [s]
#   Arrays, one element per panel p (top to bottom):
#   panel_ylabel[p], panel_y2label[p]   axis labels (enhanced text; the right
#                  axis is shown only when a line of the panel is on it)
#   Arrays, one element per series k:
#   series_panel[k]   the panel it is drawn in
#   series_kind[k]    what it is: a kind of the style table below
#   series_colour[k]  palette colour (1, 2, …) of the palette kinds
#   series_axis[k]    1 left axis, 2 right axis
#   series_key[k]     its key entry (enhanced text)
#   Optional, one element per phase i (a run with phases), by start time:
#   nphases, phase_start[i], phase_end[i] [s], phase_name[i] (plain text):
#   shaded in turn behind every panel, named at the top of the first.
#
# Curves are drawn in layers (0 shading, 1 references, estimates and noisy
# errors, 2 the measured trajectories, drawn last so they stay visible); the
# key lists the series of a panel in the order given.

required = "datafile outfile figure_title figure_note tmin tmax panel_ylabel panel_y2label " \
  . "series_panel series_kind series_colour series_axis series_key"
do for [name in required] {
  if (!exists(name)) { exit error sprintf("teleop_plot.gp: %s is not set (see the script's header)", name) }
}

# ------------------------------------------------------------------ styles

# The kinds of one fixed style: line style i is the i-th kind.
fixed_kinds  = "master slave obstacle intent operator environment rfob_master rfob_slave eps_x eps_f"
fixed_layers = "2      2     1        1      2        2           1           1          2     1"
set style line 1  lc rgb '#1f77b4' lw 2.5          # x_m, master
set style line 2  lc rgb '#d62728' lw 1.5          # x_s, slave
set style line 3  lc rgb '#000000' lw 1.5 dt (9,5) # x_e, obstacle
set style line 4  lc rgb '#8c8c8c' lw 1            # x_h, operator intent
set style line 5  lc rgb '#1f77b4' lw 2.5          # f_op, operator (under −f_env when transparent)
set style line 6  lc rgb '#d62728' lw 1.5          # −f_env
set style line 7  lc rgb '#6baed6' lw 1 dt (5,3)   # f̂_m, master RFOB
set style line 8  lc rgb '#fb9a60' lw 1 dt (5,3)   # −f̂_s, slave RFOB
set style line 9  lc rgb '#6a3d9a' lw 1.5          # ε_x−
set style line 10 lc rgb '#33a02c' lw 1            # ε_F+

# The kinds drawn in palette colours (any number of manipulators and
# functions): line style 10·(j+1) + colour for the j-th kind.
palette_kinds  = "position rfob error_position error_force"
palette_layers = "2        1    2              1"
palette = "#1f77b4 #d62728 #2ca02c #9467bd #ff7f0e #8c564b #e377c2 #17becf"
do for [c=1:words(palette)] {
  set style line 20+c lc rgb word(palette, c) lw 2           # x_<id>
  set style line 30+c lc rgb word(palette, c) lw 1 dt (5,3)  # f̂_<id>, RFOB
  set style line 40+c lc rgb word(palette, c) lw 1.5         # position-kind ε
  set style line 50+c lc rgb word(palette, c) lw 1           # force-kind ε
}

# The kind 'contact' is the shaded band of contact ticks (layer 0, on the
# right axis scaled to [0:1] when no line uses it).
contact_style = "fs transparent solid 0.14 noborder lc rgb '#f0a030'"

nseries = |series_kind|
npanels = |panel_ylabel|
array series_style[nseries]
array series_layer[nseries]
do for [k=1:nseries] {
  series_style[k] = 0
  if (series_kind[k] eq 'contact') { series_style[k] = -1; series_layer[k] = 0 }
  do for [i=1:words(fixed_kinds)] {
    if (word(fixed_kinds, i) eq series_kind[k]) {
      series_style[k] = i
      series_layer[k] = word(fixed_layers, i) + 0
    }
  }
  do for [j=1:words(palette_kinds)] {
    if (word(palette_kinds, j) eq series_kind[k]) {
      series_style[k] = 10 * (j + 1) + (series_colour[k] - 1) % words(palette) + 1
      series_layer[k] = word(palette_layers, j) + 0
    }
  }
  if (series_style[k] == 0) {
    exit error sprintf("teleop_plot.gp: series %d has the unknown kind '%s'", k, series_kind[k])
  }
}

# ------------------------------------------------------------------ figure

set encoding utf8
set terminal pngcairo enhanced size 1400,1100 font 'Sans,11' linewidth 1.0
set output outfile
set xrange [tmin:tmax]
set grid xtics ytics lc rgb '#d9d9d9' lw 1 dt 1
set border lw 1.2
set tics out nomirror
# Key in one row just above each panel's top-right corner, off the data.
set key at graph 1, graph 1.005 bottom right horizontal maxrows 1 nobox noopaque samplen 2.5 width 1.5 font ',10.5'
set multiplot layout npanels,1 title figure_title noenhanced font ',14' margins 0.075,0.925,0.065,0.935 spacing 0,0.045

# The plot clauses of series k: its curve (column k+1 of the data file) and
# its key entry.
look(k) = series_layer[k] == 0 ? "with fillsteps " . contact_style \
                               : sprintf("with lines ls %d", series_style[k])
curve_clause(k) = sprintf("datafile using 1:%d axes x1y%d %s notitle", k + 1, series_axis[k], look(k))
key_clause(k) = sprintf("keyentry %s title series_key[%d]", look(k), k)

# Phases: alternate shades behind the curves, a line where each begins.
if (exists("nphases")) {
  do for [i=1:nphases] {
    set object 100+i rect from first phase_start[i], graph 0 to first phase_end[i], graph 1 behind \
      fc rgb (i % 2 ? '#eef0fb' : '#f7f7f7') fs solid 1.0 noborder
    set arrow 100+i from first phase_start[i], graph 0 to first phase_start[i], graph 1 nohead \
      back lc rgb '#7777aa' lw 1 dt (4,4)
  }
}

do for [p=1:npanels] {
  if (exists("nphases")) {
    do for [i=1:nphases] {
      if (p == 1) {
        set label 100+i phase_name[i] at first phase_start[i], graph 0.97 offset 0.4,0 left \
          noenhanced front font ',9' tc rgb '#44448a'
      } else {
        unset label 100+i
      }
    }
  }
  # Curves in layer order without titles, then the key as keyentry items in
  # the given order (so the key reads f_op, −f_env, … whatever the drawing
  # order).
  clauses = ""; on_y2 = 0; band = 0
  do for [layer=0:2] {
    do for [k=1:nseries] {
      if (series_panel[k] == p && series_layer[k] == layer) { clauses = clauses . curve_clause(k) . ", " }
    }
  }
  do for [k=1:nseries] {
    if (series_panel[k] == p) {
      clauses = clauses . key_clause(k) . ", "
      if (series_layer[k] == 0) { band = 1 }
      if (series_layer[k] > 0 && series_axis[k] == 2) { on_y2 = 1 }
    }
  }
  set ylabel panel_ylabel[p] offset 1,0
  set ytics nomirror
  set autoscale y
  if (on_y2) {
    set y2label panel_y2label[p] offset -1,0
    set y2tics
    set autoscale y2
  } else {
    unset y2label
    unset y2tics
    if (band) { set y2range [0:1] }
  }
  if (p == npanels) {
    set format x '%g'
    set xlabel 'time t [s]'
    set label 99 figure_note at screen 0.995,0.008 right noenhanced font ',8' tc rgb '#888888'
  } else {
    set format x ''
    unset xlabel
  }
  set xzeroaxis lt 1 lc rgb '#999999' lw 1
  eval "plot " . clauses[1:strlen(clauses) - 2]
  if (p == npanels) { unset label 99 }
}
unset multiplot
set output
