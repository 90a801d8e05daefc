// Landmarks and headings that Swagger UI's layout lacks. Its layout holds the operations in a
// <main> of its own, so the page's other parts get landmarks of their own (not one around all),
// and the operations a level-2 heading between the title (h1) and the tags (h3).
// A classic script between Swagger UI's bundle and drf-spectacular's start-up script: it adds
// its plugin to the bundle's call that the start-up script makes.
"use strict";

(() => {
  const bundle = window.SwaggerUIBundle;

  const inRegion = (label) => (Original, system) => (props) =>
    system.React.createElement("section", { "aria-label": label }, system.React.createElement(Original, props));

  const AccessibleLayout = () => ({
    wrapComponents: {
      InfoContainer: inRegion("About the API"),
      AuthorizeBtnContainer: inRegion("Authorization"),
      operations: (Original, system) => (props) =>
        system.React.createElement(
          system.React.Fragment,
          null,
          system.React.createElement("h2", { className: "api-docs-operations" }, "Endpoints"),
          system.React.createElement(Original, props),
        ),
    },
  });

  function withAccessibleLayout(options) {
    return bundle({ ...options, plugins: [...(options.plugins || []), AccessibleLayout] });
  }
  window.SwaggerUIBundle = Object.assign(withAccessibleLayout, bundle);
})();
