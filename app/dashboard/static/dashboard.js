// PSALM-V dashboard: refreshes parts of the page while jobs run and sends the forms and
// buttons to the JSON API, showing its errors as it states them. No dependencies.
"use strict";

(function () {
  const POLL_MS = 2000;

  function describe(body, status) {
    // FastAPI errors: {"detail": "text"} or {"detail": [{"loc": [...], "msg": "..."}]}
    if (!body || body.detail === undefined) return ["HTTP " + status];
    if (typeof body.detail === "string") return [body.detail];
    return body.detail.map(function (d) {
      return (d.loc || []).join(".") + ": " + d.msg;
    });
  }

  function showErrors(box, lines) {
    box.textContent = "";
    lines.forEach(function (line) {
      const p = document.createElement("p");
      p.className = "error";
      p.textContent = line;
      box.appendChild(p);
    });
  }

  async function readJson(response) {
    try { return await response.json(); } catch (e) { return null; }
  }

  // ------------------------------------------------------------------ job page

  const jobBody = document.getElementById("job-body");
  let params = new URLSearchParams(window.location.search);
  let timer = null;

  async function refreshJob() {
    const open = Array.from(jobBody.querySelectorAll("details[open]")).map((d) => d.id);
    const hadOpen = jobBody.querySelectorAll("details.iteration").length > 0;
    const url = "/jobs/" + jobBody.dataset.job + "/body?" + params.toString();
    const response = await fetch(url, { headers: { accept: "text/html" } });
    if (!response.ok) return;
    jobBody.innerHTML = await response.text();
    if (hadOpen) {
      jobBody.querySelectorAll("details.iteration").forEach(function (d) {
        if (open.indexOf(d.id) >= 0) d.open = true;
      });
    }
    schedule();
  }

  function schedule() {
    clearTimeout(timer);
    const head = document.getElementById("job-head");
    if (head && head.dataset.active === "true") timer = setTimeout(refreshJob, POLL_MS);
  }

  if (jobBody) {
    schedule();
    jobBody.addEventListener("submit", function (event) {
      const form = event.target;
      if (!form.hasAttribute("data-refresh-form")) return;
      event.preventDefault();
      new FormData(form).forEach(function (value, key) { params.set(key, value); });
      history.replaceState(null, "", "?" + params.toString());
      refreshJob();
    });
    jobBody.addEventListener("click", async function (event) {
      const button = event.target.closest("button[data-post]");
      if (!button) return;
      const box = document.getElementById("action-errors");
      box.textContent = "";
      button.disabled = true;
      const response = await fetch(button.dataset.post, { method: "POST" });
      if (!response.ok) {
        showErrors(box, describe(await readJson(response), response.status));
        button.disabled = false;
        return;
      }
      await refreshJob();
    });
  }

  // ------------------------------------------------------------------ job list

  const rows = document.getElementById("job-rows");
  function scheduleRows() {
    const table = rows.querySelector("table");
    if (table && table.dataset.active === "true") {
      setTimeout(async function () {
        const response = await fetch(rows.dataset.refresh);
        if (response.ok) rows.innerHTML = await response.text();
        scheduleRows();
      }, POLL_MS);
    }
  }
  if (rows) scheduleRows();

  const submit = document.getElementById("submit-job");
  if (submit) {
    const envName = document.getElementById("env-name");
    const pddlOnly = submit.querySelector(".pddl-only");
    const toggle = function () { pddlOnly.hidden = envName.value !== "pddl"; };
    envName.addEventListener("change", toggle);
    toggle();

    submit.addEventListener("submit", async function (event) {
      event.preventDefault();
      const box = document.getElementById("submit-errors");
      box.textContent = "";
      const form = new FormData(submit);
      const problems = [];
      let options = {};
      const text = String(form.get("options") || "").trim();
      if (text) {
        try {
          options = JSON.parse(text);
          if (typeof options !== "object" || options === null || Array.isArray(options)) {
            throw new Error("not an object");
          }
        } catch (e) {
          problems.push("other options: not a JSON object (" + e.message + ")");
        }
      }
      if (envName.value === "pddl") {
        for (const name of ["domain", "problem"]) {
          const file = form.get(name + "_file");
          if (file && file.size) options[name] = await file.text();
          else if (options[name] === undefined) problems.push(name + ".pddl: choose a file");
        }
      }
      if (problems.length) { showErrors(box, problems); return; }
      const budget = {};
      for (const key of ["max_iterations", "max_steps", "planner_timeout_s", "max_wall_s"]) {
        const value = String(form.get(key) || "").trim();
        if (value !== "") budget[key] = Number(value);
      }
      const ablations = {};
      for (const key of ["prospection", "error_prediction", "problem_check", "hard_evidence", "persistence"]) {
        ablations[key] = form.get(key) === "on";
      }
      const request = {
        env: { name: envName.value, options: options },
        proposer: form.get("proposer"),
        seed: Number(form.get("seed") || 0),
        budget: budget,
        ablations: ablations,
      };
      const response = await fetch("/api/v1/jobs", {
        method: "POST",
        headers: { "content-type": "application/json" },
        body: JSON.stringify(request),
      });
      const body = await readJson(response);
      if (response.status === 201 && body) {
        window.location.href = "/jobs/" + body.id;
        return;
      }
      showErrors(box, describe(body, response.status));
    });
  }
})();
