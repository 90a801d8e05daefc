// The rating step: each point chosen is logged at once, so that a reload shows it again.

import { EventLog } from "./events.js";

const form = document.querySelector("form[data-rating]");
if (form) {
  const log = new EventLog(form.dataset.eventsUrl, { immediate: true });
  for (const input of form.querySelectorAll("input[name=value]")) {
    input.addEventListener("change", () => log.add("rate", { value: Number(input.value) }));
  }
}
