"""The HTML dashboard: job list, job pages with live progress, belief trees, domain diffs,
images and metric plots. Rendered on the server (Jinja2); a small vendored script refreshes
parts of a page and sends the forms to the JSON API."""
