// The theory page quotes the code that builds each LMI ("Source code in ..." blocks rendered by
// mkdocstrings); show those quotes expanded, next to the equations they implement.
document$.subscribe(() => {
  document.querySelectorAll("details.mkdocstrings-source").forEach((d) => {
    d.open = true;
  });
});
