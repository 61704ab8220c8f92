# teleop_plot DIR [--out FILE] [--keep-script]: render a run directory's
# trace.csv (+ summary.json) to plot.png with gnuplot.
add_executable(teleop_plot main.cpp)
target_link_libraries(teleop_plot PRIVATE teleop_launcher CLI11::CLI11 teleop_warnings)
install(TARGETS teleop_plot)
